//! `tagtrail detect`: markers in images, as a JSON document or a table.
//!
//! Contract (other tools depend on it): one JSON document
//! `{"detector":"tagtrail <version>","images":[{"file","width","height","ms","markers":[{"dict","id","corners"}]}]}`
//! with corners TL,TR,BR,BL in pixels (integer = pixel centre) and `ms` the detection time
//! without decoding. A file that cannot be read gets an `"error"` field instead, is reported
//! on stderr, the others are still processed, and the exit status is 1.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde_json::{Value, json};
use tagtrail_detect::{DetectConfig, Detector, overlay};
use tagtrail_markers::Dictionary;

/// Arguments of `tagtrail detect`.
#[derive(clap::Args)]
pub struct Args {
    /// Dictionary to look for (OpenCV name); repeat for several. Default DICT_6X6_250.
    #[arg(long = "dict", value_name = "DICT")]
    dicts: Vec<String>,
    /// A custom dictionary in OpenCV's YAML format; repeat for several.
    #[arg(long = "dict-file", value_name = "FILE")]
    dict_files: Vec<PathBuf>,
    /// Detector preset: standard, fast, accurate.
    #[arg(long, default_value = "standard")]
    preset: String,
    /// A detector config file (TOML, fields of DetectConfig); overrides --preset.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Also find white-on-black markers.
    #[arg(long)]
    inverted: bool,
    /// Write the JSON document here (`-` for stdout) instead of printing a table.
    #[arg(long, value_name = "OUT")]
    json: Option<PathBuf>,
    /// Write an annotated PNG per image: a file for one image, else a directory.
    #[arg(long, value_name = "PATH")]
    draw: Option<PathBuf>,
    /// Draw rejected candidates too.
    #[arg(long)]
    draw_rejected: bool,
    /// Worker threads over images (1 = one image after another; 0 = all cores). `ms` is
    /// always the time of one image's detection on one core.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Images (PNG or JPEG).
    #[arg(required = true, value_name = "IMAGES")]
    images: Vec<PathBuf>,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    let mut dicts = Vec::new();
    for name in &args.dicts {
        dicts.push(Dictionary::predefined(name)?);
    }
    for f in &args.dict_files {
        dicts.push(tagtrail_io::dictionary::read_dictionary(f)?);
    }
    if dicts.is_empty() {
        dicts.push(Dictionary::predefined("DICT_6X6_250")?);
    }
    let mut config = match &args.config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            DetectConfig::from_toml_str(&p.display().to_string(), &text)?
        }
        None => DetectConfig::preset(&args.preset)?,
    };
    if args.inverted {
        config.decode.detect_inverted = true;
    }
    let detector = Detector::new(config, dicts)?;
    let many = args.images.len() > 1;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    // Each image is independent: detect them on the pool, then report in input order.
    let results: Vec<Result<(Value, Option<String>)>> = pool.install(|| {
        use rayon::prelude::*;
        args.images
            .par_iter()
            .map(|path| detect_one(&detector, &args, path, many))
            .collect()
    });
    let mut entries = Vec::new();
    let mut failed = 0;
    for r in results {
        let (entry, table) = r?;
        if entry.get("error").is_some() {
            failed += 1;
        }
        if let (None, Some(t)) = (&args.json, table) {
            print!("{t}");
        }
        entries.push(entry);
    }
    if let Some(out) = &args.json {
        let doc = json!({"detector": format!("tagtrail {}", env!("CARGO_PKG_VERSION")), "images": entries});
        let text = serde_json::to_string_pretty(&doc)?;
        if out.as_os_str() == "-" {
            println!("{text}");
        } else {
            std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
        }
    }
    Ok(if failed > 0 { 1 } else { 0 })
}

/// Detects one image: its JSON entry and, for the table, its lines. A file that cannot be
/// read becomes an entry with an `error` (reported on stderr); failing to write the
/// annotated picture is an error of the command.
fn detect_one(
    detector: &Detector,
    args: &Args,
    path: &Path,
    many: bool,
) -> Result<(Value, Option<String>)> {
    let file = path.display().to_string();
    let img = match tagtrail_io::image::load_gray(path) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("tagtrail: {e}");
            return Ok((json!({"file": file, "error": e.to_string()}), None));
        }
    };
    let t = Instant::now();
    let report = detector.detect_report(&img);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let name =
        |d: &tagtrail_detect::Detection| detector.dictionaries()[d.dictionary].name().to_string();
    let markers: Vec<Value> = report
        .detections
        .iter()
        .map(|d| {
            json!({
                "dict": name(d),
                "id": d.id,
                "corners": d.corners.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>(),
                "hamming": d.hamming,
                "refined": d.refined,
                "margin": d.margin,
                "pattern": {"judged": d.pattern.judged, "wrong": d.pattern.wrong, "quiet_judged": d.pattern.quiet_judged, "quiet_wrong": d.pattern.quiet_wrong},
            })
        })
        .collect();
    if let Some(draw) = &args.draw {
        let out = if many {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            draw.join(format!("{stem}.png"))
        } else {
            draw.clone()
        };
        tagtrail_io::image::save_rgb_png(
            &out,
            &overlay::draw_report(&img, &report, args.draw_rejected),
        )?;
    }
    let mut table = format!(
        "{file}: {}x{}, {} marker(s), {ms:.1} ms\n",
        img.width(),
        img.height(),
        markers.len()
    );
    for d in &report.detections {
        let c = &d.corners;
        table.push_str(&format!(
            "  {:<22} id {:>4}  TL ({:.2}, {:.2})  TR ({:.2}, {:.2})  BR ({:.2}, {:.2})  BL ({:.2}, {:.2})\n",
            name(d),
            d.id,
            c[0].x, c[0].y, c[1].x, c[1].y, c[2].x, c[2].y, c[3].x, c[3].y
        ));
    }
    let entry = json!({"file": file, "width": img.width(), "height": img.height(), "ms": ms, "markers": markers});
    Ok((entry, Some(table)))
}
