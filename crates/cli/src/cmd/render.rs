//! `tagtrail render`: synthetic images with exact ground truth.
//!
//! - `tagtrail render SCENE.(toml|json) -o OUT.png [--truth TRUTH.json]`: one image;
//! - `tagtrail render sequence SEQ.(toml|json) -o DIR [--jsonl] [--video OUT.mp4]`: numbered
//!   `frame_000000.png` with `truth_000000.json` (or one `truth.jsonl`), and optionally an
//!   H.264 MP4 of the same frames.
//!
//! File references inside a scene are resolved here, relative to the scene file: an image
//! texture's `source` is loaded as an image, and a layout given by a name that is not built in
//! is loaded as a layout file. The schema is in `docs/render.md`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use tagtrail_render::{Assets, LayoutSource, Renderer, Scene, Sequence, SequenceSpec, Texture};

/// Arguments of `tagtrail render`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    sequence: Option<Sub>,
    /// Scene file (TOML or JSON, by extension).
    #[arg(value_name = "SCENE", required = true)]
    scene: Option<PathBuf>,
    /// Output PNG.
    #[arg(short, long, value_name = "OUT.png", required = true)]
    output: Option<PathBuf>,
    /// Write the truth as JSON here.
    #[arg(long, value_name = "TRUTH.json")]
    truth: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Render a sequence (camera sweep or tripod with a moving robot) frame by frame.
    Sequence(SequenceArgs),
}

/// Options of both forms.
#[derive(clap::Args)]
struct Common {
    /// Replace the scene's camera by an OpenCV camera file (YAML or XML).
    #[arg(long, value_name = "CAMERA.yml|xml")]
    camera: Option<PathBuf>,
    /// Replace the scene's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Render rows on all cores (the images are the same).
    #[arg(long)]
    parallel: bool,
}

#[derive(clap::Args)]
struct SequenceArgs {
    /// Sequence file (TOML or JSON): `scene`, `fps`, `frames`, `motion`.
    #[arg(value_name = "SEQUENCE")]
    spec: PathBuf,
    /// Output folder for `frame_NNNNNN.png` and the truth.
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Write all truths to `DIR/truth.jsonl`, one line per frame, instead of one JSON each.
    #[arg(long)]
    jsonl: bool,
    /// Also write the frames as an H.264 MP4.
    #[arg(long, value_name = "OUT.mp4")]
    video: Option<PathBuf>,
    /// Do not write PNG frames (only the truth, and the video if asked).
    #[arg(long)]
    no_frames: bool,
    /// Number of frames to render (overrides the file's `frames`).
    #[arg(long, value_name = "N")]
    frames: Option<usize>,
    #[command(flatten)]
    common: Common,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    if let Some(Sub::Sequence(s)) = args.sequence {
        return run_sequence(s);
    }
    let (Some(scene_path), Some(output)) = (args.scene, args.output) else {
        bail!("give a scene file and -o OUT.png, or `tagtrail render sequence`");
    };
    let text = read_text(&scene_path)?;
    let mut scene = parse(
        &scene_path,
        &text,
        Scene::from_toml_str,
        Scene::from_json_str,
    )?;
    apply_common(&mut scene, &args.common)?;
    let assets = resolve_files(&mut scene, &scene_path)?;
    let mut renderer = Renderer::new(scene, &assets)
        .with_context(|| format!("preparing scene {}", scene_path.display()))?;
    renderer.set_parallel(args.common.parallel);
    let out = renderer
        .render()
        .with_context(|| format!("rendering {}", scene_path.display()))?;
    tagtrail_io::image::save_gray_png(&output, &out.image)?;
    if let Some(t) = &args.truth {
        let json = serde_json::to_string_pretty(&out.truth)?;
        write_file(t, json.as_bytes())?;
    }
    let visible = out.truth.markers.iter().filter(|m| m.visible).count();
    eprintln!(
        "wrote {} ({}x{}, {} of {} markers visible)",
        output.display(),
        out.image.width(),
        out.image.height(),
        visible,
        out.truth.markers.len()
    );
    Ok(0)
}

fn run_sequence(args: SequenceArgs) -> Result<i32> {
    let text = read_text(&args.spec)?;
    let mut spec = parse(
        &args.spec,
        &text,
        SequenceSpec::from_toml_str,
        SequenceSpec::from_json_str,
    )?;
    apply_common(&mut spec.scene, &args.common)?;
    if let Some(n) = args.frames {
        spec.frames = Some(n);
    }
    let fps = spec.fps;
    let assets = resolve_files(&mut spec.scene, &args.spec)?;
    let mut seq = Sequence::new(spec, &assets)
        .with_context(|| format!("preparing sequence {}", args.spec.display()))?;
    seq.set_parallel(args.common.parallel);
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let camera = seq.renderer().scene().camera;
    let mut video = match &args.video {
        Some(p) => Some(
            tagtrail_video::Mp4Writer::create(
                p,
                camera.width as usize,
                camera.height as usize,
                fps,
            )
            .with_context(|| format!("creating {}", p.display()))?,
        ),
        None => None,
    };
    let jsonl_path = args.output.join("truth.jsonl");
    let mut jsonl = match args.jsonl {
        true => Some(std::io::BufWriter::new(
            std::fs::File::create(&jsonl_path)
                .with_context(|| format!("creating {}", jsonl_path.display()))?,
        )),
        false => None,
    };
    let total = seq.frames();
    let mut written = 0;
    for frame in seq {
        let f = frame
            .with_context(|| format!("rendering frame {written} of {}", args.spec.display()))?;
        if !args.no_frames {
            let png = args.output.join(format!("frame_{:06}.png", f.index));
            tagtrail_io::image::save_gray_png(&png, &f.image)?;
        }
        match &mut jsonl {
            Some(w) => {
                serde_json::to_writer(&mut *w, &f.truth)?;
                writeln!(w).with_context(|| format!("writing {}", jsonl_path.display()))?;
            }
            None => {
                let p = args.output.join(format!("truth_{:06}.json", f.index));
                write_file(&p, serde_json::to_string_pretty(&f.truth)?.as_bytes())?;
            }
        }
        if let (Some(v), Some(p)) = (&mut video, &args.video) {
            v.write(&f.image)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        written += 1;
    }
    if let Some(mut w) = jsonl {
        w.flush()
            .with_context(|| format!("writing {}", jsonl_path.display()))?;
    }
    if let (Some(v), Some(p)) = (video, &args.video) {
        v.finish()
            .with_context(|| format!("finishing {}", p.display()))?;
    }
    eprintln!(
        "wrote {written} of {total} frames to {}",
        args.output.display()
    );
    Ok(0)
}

fn apply_common(scene: &mut Scene, c: &Common) -> Result<()> {
    if let Some(p) = &c.camera {
        scene.camera =
            tagtrail_io::camera::read_camera(p, Some((scene.camera.width, scene.camera.height)))?
                .camera;
    }
    if let Some(s) = c.seed {
        scene.seed = s;
    }
    Ok(())
}

/// Loads the images the scene's textures name and inlines layout files, both relative to
/// the scene file's folder.
fn resolve_files(scene: &mut Scene, scene_path: &Path) -> Result<Assets> {
    let dir = scene_path.parent().unwrap_or(Path::new(""));
    let mut assets = Assets::new();
    let inline = |l: &mut LayoutSource| -> Result<()> {
        if let LayoutSource::Builtin(name) = l
            && tagtrail_markers::builtin::by_name(name).is_none()
        {
            let path = dir.join(&*name);
            let layout = tagtrail_io::layout::load_layout(&path.to_string_lossy())?;
            *l = LayoutSource::Inline(Box::new(layout));
        }
        Ok(())
    };
    for plane in &mut scene.planes {
        match &mut plane.texture {
            Texture::Layout { layout } => inline(layout)?,
            Texture::Image {
                source, markers, ..
            } => {
                if let Some(l) = markers {
                    inline(l)?;
                }
                if assets.get(source).is_none() {
                    let img = tagtrail_io::image::load_gray(&dir.join(&*source))?;
                    assets.insert(source.clone(), Arc::new(img));
                }
            }
            _ => {}
        }
    }
    Ok(assets)
}

fn parse<T, E: std::fmt::Display>(
    path: &Path,
    text: &str,
    toml: impl Fn(&str) -> Result<T, E>,
    json: impl Fn(&str) -> Result<T, E>,
) -> Result<T> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let parsed = match ext.as_str() {
        "json" => json(text),
        "toml" => toml(text),
        other => bail!(
            "{}: unknown scene format `.{other}` (use .toml or .json)",
            path.display()
        ),
    };
    parsed.map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(d) = path.parent()
        && !d.as_os_str().is_empty()
    {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}
