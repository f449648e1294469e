//! `tagtrail ideal`: the ideal path as a graph: extract it from an image of the arena
//! (`from-image`), and summarise or check an ideal file (`show`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde_json::json;
use tagtrail_evaluate::compare::{Comparison, compare};
use tagtrail_evaluate::extract::{ExtractConfig, centre_offsets, extract_track};
use tagtrail_evaluate::{GraphOptions, Similarity, TrackGraph};
use tagtrail_io::trace::ideal::{write_eyantra_ideal, write_track_json};
use tagtrail_io::trace::{IdealFormat, IdealOptions, read_ideal};

use super::evaluate::{parse_pair, write_out};

/// Arguments of `tagtrail ideal`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Extract the drawn line from an image of the whole arena, as a graph.
    FromImage(FromImageArgs),
    /// Summarise an ideal path: nodes, branches, lengths, and what is wrong with it.
    Show(ShowArgs),
}

#[derive(clap::Args)]
struct FromImageArgs {
    /// The image (PNG or JPEG) spanning the arena.
    #[arg(value_name = "IMAGE")]
    image: PathBuf,
    /// Size of the arena the image spans, cm: W or W,H.
    #[arg(long, value_name = "W[,H]")]
    size_cm: String,
    /// Write the line as an e-Yantra ideal file (x_cm y_cm prev next branch).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write the line as JSON (a layout track, metres).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write a picture of the graph with its node ids (SVG; over the --compare file if given).
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Working resolution for the topology, pixels per cm.
    #[arg(long, default_value_t = 10.0)]
    px_per_cm: f64,
    /// Gray level between ink and paper (default: Otsu's).
    #[arg(long)]
    threshold: Option<f64>,
    /// Compare with this ideal file (e-Yantra, CSV, JSON, SVG, layout).
    #[arg(long, value_name = "IDEAL")]
    compare: Option<String>,
    /// Map the --compare file into the image's frame first: SCALE,TX_CM,TY_CM or
    /// SCALE,ROT_DEG,TX_CM,TY_CM (p = scale·R·p_file + t). For the e-Yantra 2012 files:
    /// 1.0048,1.69,2.75.
    #[arg(long, value_name = "S,[ROT,]TX,TY", allow_hyphen_values = true)]
    compare_transform: Option<String>,
    /// Print the summary as JSON.
    #[arg(long)]
    print_json: bool,
}

#[derive(clap::Args)]
struct ShowArgs {
    /// The ideal path.
    #[arg(value_name = "IDEAL")]
    ideal: String,
    /// Format: auto, eyantra, eyantra-pixels, csv, json, svg, layout.
    #[arg(long, default_value = "auto")]
    ideal_format: IdealFormat,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    match args.command {
        Command::FromImage(a) => from_image(a),
        Command::Show(a) => show(a),
    }
}

fn load_graph(name: &str, format: IdealFormat) -> Result<TrackGraph> {
    let f = read_ideal(
        name,
        &IdealOptions {
            format,
            ..Default::default()
        },
    )?;
    for w in &f.warnings {
        eprintln!("tagtrail: {name}: {w}");
    }
    TrackGraph::from_track(&f.track, Some(&f.branch_ids), GraphOptions::default())
        .with_context(|| format!("{name}: the ideal path"))
}

fn transform(s: &str) -> Result<Similarity> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--compare-transform `{s}`"))?;
    let (scale, rot, tx, ty) = match v.as_slice() {
        [s, x, y] => (*s, 0.0, *x, *y),
        [s, r, x, y] => (*s, *r, *x, *y),
        _ => bail!("--compare-transform `{s}`: expected SCALE,TX,TY or SCALE,ROT_DEG,TX,TY"),
    };
    Ok(Similarity {
        scale,
        rotation: rot.to_radians(),
        translation: [tx / 100.0, ty / 100.0],
    })
}

fn comparison_text(c: &Comparison) -> String {
    let cm = |v: f64| format!("{:.2}", v * 100.0);
    let mut s = format!(
        "compared: extracted {} nodes / {} branches, reference {} nodes / {} branches\n  nodes matched {}, branches matched {}\n",
        c.counts[0][0],
        c.counts[0][1],
        c.counts[1][0],
        c.counts[1][1],
        c.nodes.len(),
        c.branches.len()
    );
    let dn: Vec<f64> = c.nodes.iter().map(|n| n.2).collect();
    if !dn.is_empty() {
        let mut d = dn.clone();
        d.sort_by(f64::total_cmp);
        s.push_str(&format!(
            "  matched node distance: median {} cm, max {} cm\n",
            cm(d[d.len() / 2]),
            cm(d[d.len() - 1])
        ));
    }
    for (id, p) in &c.only_a {
        s.push_str(&format!(
            "  only extracted: node {id} at ({}, {}) cm\n",
            cm(p[0]),
            cm(p[1])
        ));
    }
    for (id, p) in &c.only_b {
        s.push_str(&format!(
            "  only reference: node {id} at ({}, {}) cm\n",
            cm(p[0]),
            cm(p[1])
        ));
    }
    for (l, a, b, len) in &c.branches_only_a {
        s.push_str(&format!(
            "  only extracted: branch {l} ({a} -> {b}, {} cm)\n",
            cm(*len)
        ));
    }
    for (l, a, b, len) in &c.branches_only_b {
        s.push_str(&format!(
            "  only reference: branch {l} ({a} -> {b}, {} cm)\n",
            cm(*len)
        ));
    }
    for (name, d) in [
        ("extracted -> reference", &c.a_to_b),
        ("reference -> extracted", &c.b_to_a),
    ] {
        s.push_str(&format!(
            "  centre-lines {name}: {} points, mean {} median {} p95 {} max {} cm ({} farther than the radius)\n",
            d.points, cm(d.mean), cm(d.median), cm(d.p95), cm(d.max), d.unmatched
        ));
    }
    s
}

fn from_image(a: FromImageArgs) -> Result<i32> {
    let size = if a.size_cm.contains(',') {
        let (w, h) = parse_pair(&a.size_cm).context("--size-cm")?;
        [w / 100.0, h / 100.0]
    } else {
        let w: f64 = a
            .size_cm
            .trim()
            .parse()
            .with_context(|| format!("--size-cm `{}`", a.size_cm))?;
        [w / 100.0, w / 100.0]
    };
    let img = tagtrail_io::image::load_gray(&a.image)?;
    let cfg = ExtractConfig {
        px_per_cm: a.px_per_cm,
        threshold: a.threshold,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let ex = extract_track(&img, size, &cfg).with_context(|| a.image.display().to_string())?;
    let secs = t0.elapsed().as_secs_f64();
    let graph = TrackGraph::from_track(&ex.track, None, GraphOptions::default())
        .or_else(|_| {
            // A drawing whose first and last branches do not connect still makes a graph:
            // judge it with the start and finish given to `tagtrail evaluate`.
            let mut t = ex.track.clone();
            t.start = t.paths.first().map(|p| p.from);
            t.finish = t.start;
            TrackGraph::from_track(&t, None, GraphOptions::default())
        })
        .with_context(|| format!("{}: the extracted line", a.image.display()))?;
    let offsets = centre_offsets(
        &img,
        size,
        &ex.track,
        (ex.levels[0] + ex.levels[1]) / 2.0,
        0.03,
    );
    let mut off = offsets.clone();
    off.sort_by(f64::total_cmp);
    let q = |f: f64| {
        off.get(((off.len().max(1) - 1) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(0.0)
            * 100.0
    };
    let mut text = format!(
        "{}: {} nodes, {} branches, {:.1} cm of line in {:.1} s\n  line width {:.2} cm (5-95%: {:.2}-{:.2}), threshold {:.0} (ink {:.0}, paper {:.0}), working 1/{} of full resolution\n  dropped {} drawing(s) that are not track, pruned {} spur(s), left out {} thick branch(es); line ends at a blob (bar): nodes {:?}\n  centre-line: {} points measured, {} rejected, {} sharp corner(s) restored; re-measured centre offset median {:.3} p95 {:.3} max {:.3} cm\n",
        a.image.display(),
        graph.nodes().len(),
        graph.branches().len(),
        graph.total_length() * 100.0,
        secs,
        ex.line_width_m * 100.0,
        ex.width_range_m[0] * 100.0,
        ex.width_range_m[1] * 100.0,
        ex.threshold,
        ex.levels[0],
        ex.levels[1],
        ex.factor,
        ex.dropped_components,
        ex.spurs_pruned,
        ex.thick_removed,
        ex.blob_end_nodes,
        ex.refined_points,
        ex.rejected_points,
        ex.corners,
        q(0.5),
        q(0.95),
        q(1.0),
    );
    let mut cmp_json = serde_json::Value::Null;
    let mut reference = None;
    if let Some(r) = &a.compare {
        let rg = load_graph(r, IdealFormat::Auto)?;
        let t = match &a.compare_transform {
            Some(s) => transform(s)?,
            None => Similarity::identity(),
        };
        let c = compare(&graph, &rg, &t, 0.03, 0.03, 0.03);
        text.push_str(&comparison_text(&c));
        cmp_json = serde_json::to_value(&c)?;
        let moved = tagtrail_markers::layout::Track {
            paths: rg
                .branches()
                .iter()
                .map(|b| tagtrail_markers::layout::TrackPath {
                    from: rg.nodes()[b.from].id,
                    to: rg.nodes()[b.to].id,
                    elements: vec![tagtrail_markers::layout::TrackElement::Line(
                        b.points
                            .iter()
                            .map(|p| t.apply(*p))
                            .map(|p| [p.x, p.y])
                            .collect(),
                    )],
                })
                .collect(),
            width: rg.width(),
            start: None,
            finish: None,
        };
        reference = TrackGraph::from_track(&moved, None, GraphOptions::default()).ok();
    }
    if a.print_json {
        let doc = json!({
            "image": a.image.display().to_string(),
            "nodes": graph.nodes().len(),
            "branches": graph.branches().len(),
            "length_cm": graph.total_length() * 100.0,
            "extraction": ex,
            "centre_offset_cm": {"median": q(0.5), "p95": q(0.95), "max": q(1.0), "points": off.len()},
            "comparison": cmp_json,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{text}");
    }
    if let Some(o) = &a.output {
        let ids: Vec<u32> = (1..=ex.track.paths.len() as u32).collect();
        write_eyantra_ideal(o, &ex.track, &ids, 0.005)?;
    }
    if let Some(o) = &a.json {
        write_track_json(o, &ex.track)?;
    }
    if let Some(o) = &a.svg {
        let title = format!(
            "{}: extracted line (blue) {}",
            a.image.display(),
            if reference.is_some() {
                "over the reference (red)"
            } else {
                ""
            }
        );
        write_out(
            o,
            &tagtrail_report::graph_plot(&graph, reference.as_ref(), &title, 1400.0),
        )?;
    }
    Ok(0)
}

fn show(a: ShowArgs) -> Result<i32> {
    let f = read_ideal(
        &a.ideal,
        &IdealOptions {
            format: a.ideal_format,
            ..Default::default()
        },
    )?;
    let g = TrackGraph::from_track(&f.track, Some(&f.branch_ids), GraphOptions::default())
        .with_context(|| format!("{}: the ideal path", a.ideal))?;
    let route = tagtrail_evaluate::route::Route::new(&g);
    let mut warnings = f.warnings.clone();
    warnings.extend(g.warnings().iter().cloned());
    let degrees: Vec<usize> = g.nodes().iter().map(|n| n.branches.len()).collect();
    if a.json {
        let doc = json!({
            "ideal": a.ideal,
            "nodes": g.nodes().len(),
            "branches": g.branches().len(),
            "ends": degrees.iter().filter(|d| **d == 1).count(),
            "junctions": degrees.iter().filter(|d| **d >= 3).count(),
            "length_cm": g.total_length() * 100.0,
            "route_length_cm": route.length() * 100.0,
            "start": g.nodes()[g.start()].id,
            "finish": g.nodes()[g.finish()].id,
            "warnings": warnings,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!(
            "{}: {} nodes ({} ends, {} junctions), {} branches, {:.1} cm of line; route {} -> {}: {:.1} cm",
            a.ideal,
            g.nodes().len(),
            degrees.iter().filter(|d| **d == 1).count(),
            degrees.iter().filter(|d| **d >= 3).count(),
            g.branches().len(),
            g.total_length() * 100.0,
            g.nodes()[g.start()].id,
            g.nodes()[g.finish()].id,
            route.length() * 100.0
        );
        for w in &warnings {
            println!("  warning: {w}");
        }
    }
    Ok(0)
}
