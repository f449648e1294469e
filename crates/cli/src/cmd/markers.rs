//! `tagtrail markers`: the dictionaries, and print-ready markers, sheets, boards and arenas.
//!
//! Contract: `markers single --dict D --id N --pixels P -o m.png` writes exactly the image of
//! OpenCV's `generateImageMarker(D, N, P, borderBits)`: a P×P 8-bit grayscale PNG. Output
//! formats follow the file extension (`.svg`, `.pdf`, `.png`). Every error exits with 2.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::json;
use tagtrail_markers::{Dictionary, Layout, generate_dictionary, marker_image};
use tagtrail_print::units::{MM_PER_M, mm};
use tagtrail_print::{
    Artwork, CharucoBoardSpec, GridBoardSpec, Orientation, PageMode, Paper, PrintError,
    RasterOptions, SheetSpec, SingleMarker, TileOptions,
};

/// Arguments of `tagtrail markers`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Table of OpenCV's 22 predefined dictionaries.
    Dicts {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// One marker: PNG exactly as OpenCV's generateImageMarker, or SVG/PDF at a size in mm.
    Single(SingleArgs),
    /// Pages of markers with quiet zones and cut marks.
    Sheet(SheetArgs),
    /// An OpenCV GridBoard.
    Grid(GridArgs),
    /// An OpenCV ChArUco board.
    Charuco(CharucoArgs),
    /// A whole arena or any layout file, at full size or tiled onto paper.
    Arena(ArenaArgs),
    /// A new dictionary (Garrido-Jurado et al. 2014), saved as OpenCV dictionary YAML.
    Generate(GenerateArgs),
}

/// Which dictionary the markers come from.
#[derive(clap::Args)]
struct DictArgs {
    /// Dictionary (OpenCV name, case-insensitive).
    #[arg(long, value_name = "DICT", default_value = "DICT_6X6_250")]
    dict: String,
    /// A custom dictionary in OpenCV's YAML format (replaces --dict).
    #[arg(long, value_name = "FILE")]
    dict_file: Option<PathBuf>,
}

impl DictArgs {
    fn load(&self) -> Result<Dictionary> {
        match &self.dict_file {
            Some(p) => Ok(tagtrail_io::dictionary::read_dictionary(p)?),
            None => Ok(Dictionary::predefined(&self.dict)?),
        }
    }
}

/// Where to write, and raster settings.
#[derive(clap::Args)]
struct OutArgs {
    /// Output file; the format follows the extension: .svg, .pdf or .png.
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// PNG resolution, pixels per inch [default: 300; arena: 50].
    #[arg(long)]
    dpi: Option<f64>,
    /// PNG anti-aliasing: samples per pixel along each axis (1-16).
    #[arg(long, default_value_t = 4)]
    supersample: usize,
}

/// Paper for PDF pages (and SVG/PNG pages of sheets).
#[derive(clap::Args)]
struct PaperArgs {
    /// Paper: A4, A3, A2, A1, A0, Letter, Legal, Tabloid.
    #[arg(long, value_name = "NAME")]
    paper: Option<String>,
    /// Turn the paper to landscape.
    #[arg(long)]
    landscape: bool,
    /// Page margin that only marks and labels enter, mm.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    margin_mm: f64,
}

impl PaperArgs {
    fn paper(&self) -> Result<Option<Paper>> {
        match &self.paper {
            Some(name) => self.paper_or(name).map(Some),
            None => Ok(None),
        }
    }

    fn paper_or(&self, default: &str) -> Result<Paper> {
        let p = Paper::by_name(self.paper.as_deref().unwrap_or(default))?;
        Ok(if self.landscape { p.landscape() } else { p })
    }

    fn margin(&self) -> Result<f64> {
        if !(self.margin_mm.is_finite() && self.margin_mm >= 0.0) {
            bail!(
                "--margin-mm must be finite and >= 0, got {}",
                self.margin_mm
            );
        }
        Ok(mm(self.margin_mm))
    }
}

#[derive(clap::Args)]
struct SingleArgs {
    #[command(flatten)]
    dict: DictArgs,
    /// Marker id.
    #[arg(long)]
    id: usize,
    /// PNG side in pixels (the image is exactly OpenCV's generateImageMarker).
    #[arg(long, value_name = "N")]
    pixels: Option<usize>,
    /// Marker side including its black border, mm (SVG/PDF; or PNG together with --dpi).
    #[arg(long, value_name = "MM")]
    size_mm: Option<f64>,
    /// Black border, cells (OpenCV's borderBits).
    #[arg(long, default_value_t = 1)]
    border_bits: usize,
    /// White quiet zone around the marker, mm (SVG/PDF) [default: one cell].
    #[arg(long, value_name = "MM")]
    quiet_mm: Option<f64>,
    /// Print dictionary, id and size under the marker (SVG/PDF).
    #[arg(long)]
    caption: bool,
    #[command(flatten)]
    paper: PaperArgs,
    #[command(flatten)]
    out: OutArgs,
}

#[derive(clap::Args)]
struct SheetArgs {
    #[command(flatten)]
    dict: DictArgs,
    /// First id; the others follow.
    #[arg(long, default_value_t = 0)]
    first_id: usize,
    /// Number of markers [default: as many as fit on one page].
    #[arg(long)]
    count: Option<usize>,
    /// Marker side including its black border, mm.
    #[arg(long, value_name = "MM")]
    size_mm: f64,
    /// Black border, cells.
    #[arg(long, default_value_t = 1)]
    border_bits: usize,
    /// White quiet zone around each marker, inside its cut lines, mm [default: one cell].
    #[arg(long, value_name = "MM")]
    quiet_mm: Option<f64>,
    /// Gutter between the cut boxes, mm.
    #[arg(long, default_value_t = 8.0, value_name = "MM")]
    gap_mm: f64,
    /// Print dictionary, id and size under each marker (SVG/PDF).
    #[arg(long)]
    caption: bool,
    #[command(flatten)]
    paper: PaperArgs,
    #[command(flatten)]
    out: OutArgs,
}

/// Options shared by the boards.
#[derive(clap::Args)]
struct BoardArgs {
    /// Id of the first marker.
    #[arg(long, default_value_t = 0)]
    first_id: usize,
    /// White margin around the board, metres (OpenCV's marginSize).
    #[arg(long, default_value_t = 0.01, value_name = "M")]
    board_margin: f64,
    /// Black border of the markers, cells.
    #[arg(long, default_value_t = 1)]
    border_bits: usize,
    /// Describe the board under it (SVG/PDF).
    #[arg(long)]
    caption: bool,
    /// Also write the board's layout file (TOML), for detection and calibration.
    #[arg(long, value_name = "FILE")]
    layout_out: Option<PathBuf>,
}

#[derive(clap::Args)]
struct GridArgs {
    #[command(flatten)]
    dict: DictArgs,
    /// Markers per row.
    #[arg(long)]
    x: usize,
    /// Rows of markers.
    #[arg(long)]
    y: usize,
    /// Marker side, metres.
    #[arg(long, value_name = "M")]
    marker: f64,
    /// Gap between markers, metres.
    #[arg(long, value_name = "M")]
    separation: f64,
    #[command(flatten)]
    board: BoardArgs,
    #[command(flatten)]
    paper: PaperArgs,
    #[command(flatten)]
    out: OutArgs,
}

#[derive(clap::Args)]
struct CharucoArgs {
    #[command(flatten)]
    dict: DictArgs,
    /// Chessboard squares along x.
    #[arg(long)]
    squares_x: usize,
    /// Chessboard squares along y.
    #[arg(long)]
    squares_y: usize,
    /// Square side, metres.
    #[arg(long, value_name = "M")]
    square: f64,
    /// Marker side, metres.
    #[arg(long, value_name = "M")]
    marker: f64,
    /// OpenCV's pattern before 4.6 (differs when --squares-y is even).
    #[arg(long)]
    legacy: bool,
    #[command(flatten)]
    board: BoardArgs,
    #[command(flatten)]
    paper: PaperArgs,
    #[command(flatten)]
    out: OutArgs,
}

#[derive(clap::Args)]
struct ArenaArgs {
    /// Layout file (TOML) or built-in name (builtin, eyantra2012).
    #[arg(value_name = "LAYOUT")]
    layout: String,
    /// Print the markers from this custom dictionary (OpenCV YAML) instead of the layout's.
    #[arg(long, value_name = "FILE")]
    dict_file: Option<PathBuf>,
    /// PDF: one page of the arena's full size instead of tiles.
    #[arg(long)]
    full_size: bool,
    /// PDF tiles: overlap between neighbouring pages, mm.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    overlap_mm: f64,
    /// PDF tiles: portrait pages (default: whichever needs fewer pages).
    #[arg(long, conflicts_with = "landscape")]
    portrait: bool,
    /// PDF tiles: leave out pages with nothing printed on them.
    #[arg(long)]
    skip_blank: bool,
    #[command(flatten)]
    paper: PaperArgs,
    #[command(flatten)]
    out: OutArgs,
}

#[derive(clap::Args)]
struct GenerateArgs {
    /// Number of markers.
    #[arg(long)]
    count: usize,
    /// Bits per side of the marker (3-8).
    #[arg(long)]
    bits: usize,
    /// Random seed; the same seed gives the same dictionary.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output dictionary file (OpenCV YAML, readable by cv::aruco::Dictionary::readDictionary).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    match args.command {
        Command::Dicts { json } => dicts(json),
        Command::Single(a) => single(a),
        Command::Sheet(a) => sheet(a),
        Command::Grid(a) => grid(a),
        Command::Charuco(a) => charuco(a),
        Command::Arena(a) => arena(a),
        Command::Generate(a) => generate(a),
    }?;
    Ok(0)
}

fn dicts(as_json: bool) -> Result<()> {
    let all: Vec<Dictionary> = Dictionary::all_predefined().collect();
    if as_json {
        let rows: Vec<_> = all
            .iter()
            .map(|d| {
                json!({
                    "name": d.name(),
                    "bits": d.marker_size(),
                    "count": d.len(),
                    "min_distance": d.min_distance(),
                    "self_distance": d.min_self_distance(),
                    "correction_bits": d.max_correction_bits(),
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!(
        "{:<22} {:>5} {:>6} {:>9} {:>9} {:>11}",
        "name", "bits", "count", "min dist", "self dist", "correction"
    );
    for d in &all {
        let bits = format!("{0}x{0}", d.marker_size());
        println!(
            "{:<22} {:>5} {:>6} {:>9} {:>9} {:>11}",
            d.name(),
            bits,
            d.len(),
            d.min_distance(),
            d.min_self_distance(),
            d.max_correction_bits()
        );
    }
    Ok(())
}

/// Output formats, by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Pdf,
    Png,
}

fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "svg" => Format::Svg,
        "pdf" => Format::Pdf,
        "png" => Format::Png,
        _ => bail!(
            "{}: unknown output format `{ext}`: name the file .svg, .pdf or .png",
            path.display()
        ),
    })
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

fn size_text(art: &Artwork) -> String {
    let [w, h] = art.size();
    format!(
        "{} x {} mm",
        tagtrail_print::units::num(w * MM_PER_M, 3),
        tagtrail_print::units::num(h * MM_PER_M, 3)
    )
}

/// Writes pages as the output's format: SVG and PNG hold one page; PDF any number, laid out
/// by `mode`.
fn write_pages(pages: &[Artwork], out: &OutArgs, mode: &PageMode, default_dpi: f64) -> Result<()> {
    let path = &out.output;
    let format = format_of(path)?;
    let one_page = |format: &'static str| -> Result<&Artwork> {
        match pages {
            [page] => Ok(page),
            _ => Err(PrintError::OnePageFormat {
                pages: pages.len(),
                format,
            }
            .into()),
        }
    };
    match format {
        Format::Svg => {
            let page = one_page("SVG")?;
            write_file(path, tagtrail_print::svg(page)?.as_bytes())?;
            println!("{}: SVG, {}", path.display(), size_text(page));
        }
        Format::Pdf => {
            let bytes = tagtrail_print::pdf(pages, mode)?;
            write_file(path, &bytes)?;
            let what = match mode {
                PageMode::Exact if pages.len() == 1 => {
                    format!("1 page of {}", size_text(&pages[0]))
                }
                PageMode::Exact => format!("{} pages of {}", pages.len(), size_text(&pages[0])),
                PageMode::Tiled(t) => {
                    let tiling = tagtrail_print::tile(pages[0].size(), t)?;
                    format!(
                        "{} tiled onto {} x {} pages of {} (rows A-{}, columns 1-{})",
                        size_text(&pages[0]),
                        tiling.rows,
                        tiling.cols,
                        tiling.paper.name,
                        tagtrail_print::tiling::row_label(tiling.rows - 1),
                        tiling.cols
                    )
                }
            };
            println!("{}: PDF, {what}", path.display());
        }
        Format::Png => {
            let page = one_page("PNG")?;
            let opts = RasterOptions {
                dpi: out.dpi.unwrap_or(default_dpi),
                supersample: out.supersample,
            };
            let img = tagtrail_print::rasterize(page, &opts)?;
            tagtrail_io::image::save_gray_png(path, &img)?;
            println!(
                "{}: PNG, {}x{} px at {} dpi ({}; captions are drawn in SVG/PDF only)",
                path.display(),
                img.width(),
                img.height(),
                opts.dpi,
                size_text(page)
            );
        }
    }
    Ok(())
}

/// Millimetres from an option, checked.
fn positive_mm(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(mm(v))
    } else {
        bail!("{name} must be a positive number of millimetres, got {v}")
    }
}

fn single(a: SingleArgs) -> Result<()> {
    let dict = a.dict.load()?;
    let format = format_of(&a.out.output)?;
    if format == Format::Png {
        if a.quiet_mm.is_some() || a.caption || a.paper.paper.is_some() {
            bail!(
                "a PNG marker is exactly OpenCV's generateImageMarker image: --quiet-mm, --caption and --paper apply to SVG/PDF only"
            );
        }
        let pixels = match (a.pixels, a.size_mm) {
            (Some(p), _) => p,
            (None, Some(s)) => {
                let dpi = a.out.dpi.unwrap_or(300.0);
                if !(dpi.is_finite() && dpi > 0.0) {
                    bail!("--dpi must be a positive number, got {dpi}");
                }
                (positive_mm("--size-mm", s)? / 0.0254 * dpi).round() as usize
            }
            (None, None) => bail!("a PNG needs --pixels N (or --size-mm with --dpi)"),
        };
        let img = marker_image(&dict, a.id, pixels, a.border_bits)?;
        tagtrail_io::image::save_gray_png(&a.out.output, &img)?;
        println!(
            "{}: PNG, {pixels}x{pixels} px, {} id {}, {} border bit(s)",
            a.out.output.display(),
            dict.name(),
            a.id,
            a.border_bits
        );
        return Ok(());
    }
    if a.pixels.is_some() {
        bail!("--pixels is for PNG output; SVG and PDF take --size-mm");
    }
    let Some(size) = a.size_mm else {
        bail!("SVG and PDF output need --size-mm (the marker's side including its border)");
    };
    let quiet = a.quiet_mm.map(|q| q / MM_PER_M);
    let spec = SingleMarker {
        id: a.id,
        side: positive_mm("--size-mm", size)?,
        border_bits: a.border_bits,
        quiet,
        caption: a.caption,
    };
    let mut art = tagtrail_print::single_marker(&dict, &spec)?;
    if let Some(paper) = a.paper.paper()? {
        art = art.on_paper(&paper, a.paper.margin()?)?;
    }
    write_pages(&[art], &a.out, &PageMode::Exact, 300.0)
}

fn sheet(a: SheetArgs) -> Result<()> {
    let dict = a.dict.load()?;
    let spec = SheetSpec {
        first_id: a.first_id,
        count: a.count,
        side: positive_mm("--size-mm", a.size_mm)?,
        border_bits: a.border_bits,
        quiet: a.quiet_mm.map(|q| q / MM_PER_M),
        gap: a.gap_mm / MM_PER_M,
        margin: a.paper.margin()?,
        paper: a.paper.paper_or("A4")?,
        caption: a.caption,
    };
    let pages = tagtrail_print::marker_sheets(&dict, &spec)?;
    write_pages(&pages, &a.out, &PageMode::Exact, 300.0)
}

/// Writes a board: optionally its layout file, then the page (centred on paper if asked).
fn board(art: Artwork, board: &BoardArgs, paper: &PaperArgs, out: &OutArgs) -> Result<()> {
    if let Some(p) = &board.layout_out {
        write_layout(p, art.layout())?;
    }
    let art = match paper.paper()? {
        Some(p) => art.on_paper(&p, paper.margin()?)?,
        None => art,
    };
    write_pages(&[art], out, &PageMode::Exact, 300.0)
}

fn write_layout(path: &Path, layout: &Layout) -> Result<()> {
    tagtrail_io::layout::save_layout(path, layout)?;
    println!("{}: layout of `{}`", path.display(), layout.name);
    Ok(())
}

fn grid(a: GridArgs) -> Result<()> {
    let dict = a.dict.load()?;
    let spec = GridBoardSpec {
        markers_x: a.x,
        markers_y: a.y,
        marker: a.marker,
        separation: a.separation,
        first_id: a.board.first_id,
        margin: a.board.board_margin,
        border_bits: a.board.border_bits,
        caption: a.board.caption,
    };
    let art = tagtrail_print::grid_board(&dict, &spec)?;
    board(art, &a.board, &a.paper, &a.out)
}

fn charuco(a: CharucoArgs) -> Result<()> {
    let dict = a.dict.load()?;
    let spec = CharucoBoardSpec {
        squares_x: a.squares_x,
        squares_y: a.squares_y,
        square: a.square,
        marker: a.marker,
        first_id: a.board.first_id,
        legacy: a.legacy,
        margin: a.board.board_margin,
        border_bits: a.board.border_bits,
        caption: a.board.caption,
    };
    let art = tagtrail_print::charuco_board(&dict, &spec)?;
    board(art, &a.board, &a.paper, &a.out)
}

fn arena(a: ArenaArgs) -> Result<()> {
    let mut layout = tagtrail_io::layout::load_layout(&a.layout)?;
    let dict = match &a.dict_file {
        Some(p) => {
            let d = tagtrail_io::dictionary::read_dictionary(p)?;
            if !layout.dictionary.eq_ignore_ascii_case(d.name()) {
                eprintln!(
                    "tagtrail: note: printing the markers of `{}` from {} instead of the layout's {}",
                    d.name(),
                    p.display(),
                    layout.dictionary
                );
                layout.dictionary = d.name().to_string();
            }
            d
        }
        None => Dictionary::predefined(&layout.dictionary).with_context(|| {
            format!(
                "layout `{}` uses dictionary `{}`: give its file with --dict-file",
                a.layout, layout.dictionary
            )
        })?,
    };
    let art = Artwork::new(layout, dict).with_context(|| format!("layout {}", a.layout))?;
    let mode = if a.full_size {
        PageMode::Exact
    } else {
        let orientation = match (a.portrait, a.paper.landscape) {
            (true, _) => Orientation::Portrait,
            (_, true) => Orientation::Landscape,
            _ => Orientation::Auto,
        };
        let paper = Paper::by_name(a.paper.paper.as_deref().unwrap_or("A4"))?;
        PageMode::Tiled(TileOptions {
            paper,
            margin: a.paper.margin()?,
            overlap: a.overlap_mm / MM_PER_M,
            orientation,
            skip_blank: a.skip_blank,
        })
    };
    write_pages(&[art], &a.out, &mode, 50.0)
}

fn generate(a: GenerateArgs) -> Result<()> {
    // The dictionary is named by its file, as reading it back names it.
    let name = a
        .output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "custom".into());
    let dict = generate_dictionary(&name, a.count, a.bits, a.seed)?;
    tagtrail_io::dictionary::write_dictionary(&a.output, &dict)?;
    println!(
        "{}: {} markers of {2}x{2} bits, min distance {3}, self distance {4}, corrects {5} bit(s)",
        a.output.display(),
        dict.len(),
        dict.marker_size(),
        dict.min_distance(),
        dict.min_self_distance(),
        dict.max_correction_bits()
    );
    Ok(())
}
