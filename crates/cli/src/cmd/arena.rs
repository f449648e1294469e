//! `tagtrail arena`: the built-in layouts as TOML layout files, a summary of any layout, and
//! the import of an e-Yantra ideal file as a layout's track.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde_json::json;
use tagtrail_markers::Layout;
use tagtrail_markers::builtin::import_eyantra_ideal;
use tagtrail_print::summary::summarize;
use tagtrail_print::units::{MM_PER_M, num};

/// Arguments of `tagtrail arena`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Our arena (6x6 ft, 28 markers on all four edges, a track with a loop and a grid).
    Builtin(WriteArgs),
    /// The e-Yantra 2012 arena: its 22x2 marker strip as measured on the artwork (no track).
    Eyantra2012(WriteArgs),
    /// Summarise a layout: markers, extent, track, robot marker.
    Show(ShowArgs),
    /// Import an e-Yantra ideal file (x_cm y_cm prev next branch) as the track of a layout.
    ImportIdeal(ImportArgs),
}

#[derive(clap::Args)]
struct WriteArgs {
    /// Write the layout here instead of printing it.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ShowArgs {
    /// Layout file (TOML) or built-in name.
    #[arg(value_name = "LAYOUT")]
    layout: String,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct ImportArgs {
    /// The ideal file (tab-separated x_cm y_cm prev_node next_node branch).
    #[arg(value_name = "IDEAL_FILE")]
    ideal: PathBuf,
    /// Layout whose markers the track joins (file or built-in name).
    #[arg(long, default_value = "eyantra2012", value_name = "LAYOUT")]
    base: String,
    /// Scale applied to the file's coordinates: p = scale·p_file + offset.
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Offset added after scaling, centimetres, as X,Y.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    offset_cm: Option<String>,
    /// Width of the line, mm.
    #[arg(long, default_value_t = 20.0, value_name = "MM")]
    width_mm: f64,
    /// Write the layout here instead of printing it.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    match args.command {
        Command::Builtin(a) => emit(&tagtrail_io::layout::load_layout("builtin")?, a.output),
        Command::Eyantra2012(a) => {
            emit(&tagtrail_io::layout::load_layout("eyantra2012")?, a.output)
        }
        Command::Show(a) => show(a),
        Command::ImportIdeal(a) => import(a),
    }?;
    Ok(0)
}

/// Prints a layout's TOML, or writes it to a file.
fn emit(layout: &Layout, output: Option<PathBuf>) -> Result<()> {
    match output {
        Some(p) => {
            tagtrail_io::layout::save_layout(&p, layout)?;
            eprintln!("{}: layout `{}`", p.display(), layout.name);
        }
        None => print!("{}", layout.to_toml_string()),
    }
    Ok(())
}

fn mm(v: f64) -> String {
    num(v * MM_PER_M, 1)
}

fn show(a: ShowArgs) -> Result<()> {
    let l = tagtrail_io::layout::load_layout(&a.layout)?;
    let s = summarize(&l);
    if a.json {
        let doc = json!({
            "name": l.name,
            "dictionary": l.dictionary,
            "border_bits": l.border_bits,
            "size_m": l.size,
            "markers": s.markers,
            "id_range": s.id_range,
            "marker_sides_m": s.sides,
            "marker_extent_m": s.marker_extent,
            "charuco_corners": s.charuco_corners,
            "track": l.track.as_ref().map(|t| json!({
                "paths": s.track_paths,
                "nodes": s.track_nodes,
                "length_m": s.track_length,
                "width_m": t.width,
                "start": t.start,
                "finish": t.finish,
            })),
            "robot": l.robot.as_ref().map(|r| json!({
                "dictionary": r.dictionary,
                "id": r.id,
                "side_m": r.side,
                "height_m": r.height,
                "offset_m": r.offset,
            })),
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!("layout      {}", l.name);
    println!(
        "dictionary  {} (border {} bit(s))",
        l.dictionary, l.border_bits
    );
    println!("size        {} x {} mm", mm(l.size[0]), mm(l.size[1]));
    let ids = s
        .id_range
        .map(|(a, b)| format!(", ids {a}-{b}"))
        .unwrap_or_default();
    let sides: Vec<String> = s.sides.iter().map(|&v| format!("{} mm", mm(v))).collect();
    println!(
        "markers     {}{ids}{} ({} single, {} grid(s){})",
        s.markers,
        if sides.is_empty() {
            String::new()
        } else {
            format!(", side {}", sides.join(" / "))
        },
        l.markers.len(),
        l.grids.len(),
        if l.charuco.is_some() {
            ", a ChArUco board"
        } else {
            ""
        }
    );
    if let Some(e) = s.marker_extent {
        println!(
            "extent      markers span x {}-{} mm, y {}-{} mm",
            mm(e[0]),
            mm(e[2]),
            mm(e[1]),
            mm(e[3])
        );
    }
    if let Some(c) = &l.charuco {
        println!(
            "charuco     {}x{} squares of {} mm, markers {} mm, {} inner corners{}",
            c.squares_x,
            c.squares_y,
            mm(c.square),
            mm(c.marker),
            s.charuco_corners,
            if c.legacy { ", legacy pattern" } else { "" }
        );
    }
    match &l.track {
        Some(t) => println!(
            "track       {} branches, {} nodes, {} m long, {} mm wide, start {}, finish {}",
            s.track_paths,
            s.track_nodes,
            num(s.track_length, 3),
            mm(t.width),
            t.start.map_or("-".into(), |n| n.to_string()),
            t.finish.map_or("-".into(), |n| n.to_string())
        ),
        None => println!("track       none"),
    }
    if let Some(r) = &l.robot {
        println!(
            "robot       {} id {}, {} mm, {} mm above the floor, forward {:?}, offset ({}, {}) mm",
            r.dictionary,
            r.id,
            mm(r.side),
            mm(r.height),
            r.forward,
            mm(r.offset[0]),
            mm(r.offset[1])
        );
        println!(
            "print it    tagtrail markers single --dict {} --id {} --size-mm {} --caption -o robot.pdf",
            r.dictionary,
            r.id,
            mm(r.side)
        );
    }
    Ok(())
}

fn parse_offset(text: &str) -> Result<[f64; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let v: Vec<f64> = parts.iter().filter_map(|s| s.parse().ok()).collect();
    match v[..] {
        [x, y] if parts.len() == 2 && x.is_finite() && y.is_finite() => Ok([x, y]),
        _ => bail!("--offset-cm must be X,Y in centimetres (e.g. 1.69,2.75), got `{text}`"),
    }
}

fn import(a: ImportArgs) -> Result<()> {
    let text = std::fs::read_to_string(&a.ideal)
        .with_context(|| format!("reading {}", a.ideal.display()))?;
    let mut layout = tagtrail_io::layout::load_layout(&a.base)?;
    if !(a.scale.is_finite() && a.scale > 0.0) {
        bail!("--scale must be a positive number, got {}", a.scale);
    }
    if !(a.width_mm.is_finite() && a.width_mm > 0.0) {
        bail!("--width-mm must be a positive number, got {}", a.width_mm);
    }
    let offset_cm = match &a.offset_cm {
        Some(t) => parse_offset(t)?,
        None => {
            if a.base == "eyantra2012" && a.scale == 1.0 {
                eprintln!(
                    "tagtrail: note: the 2012 ideal file is in the original tool's frame, not the artwork's; \
                     to lay it on the printed line use --scale 1.0048 --offset-cm 1.69,2.75 (docs/layout.md)"
                );
            }
            [0.0, 0.0]
        }
    };
    let track = import_eyantra_ideal(
        &text,
        a.width_mm / MM_PER_M,
        a.scale,
        [offset_cm[0] / 100.0, offset_cm[1] / 100.0],
    )
    .with_context(|| format!("{}", a.ideal.display()))?;
    let file = a
        .ideal
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    layout.name = format!("{} with the track of {file}", layout.name);
    layout.track = Some(track);
    layout
        .validate()
        .with_context(|| format!("the layout made from {}", a.ideal.display()))?;
    let s = summarize(&layout);
    eprintln!(
        "tagtrail: {file}: {} branches, {} nodes, {} m of track",
        s.track_paths,
        s.track_nodes,
        num(s.track_length, 3)
    );
    emit(&layout, a.output)
}
