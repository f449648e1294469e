//! Repeats a video's frames until it lasts a given time: a long input for throughput and memory
//! benchmarks without rendering every frame (bench/localize.sh).
//!   cargo run --release -p tagtrail-localize --example loop_video -- IN.mp4 OUT.mp4 SECONDS

use tagtrail_video::{Mp4Source, Mp4Writer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        return Err("usage: loop_video IN.mp4 OUT.mp4 SECONDS".into());
    }
    let seconds: f64 = args[3].parse()?;
    let frames: Vec<_> = Mp4Source::open(args[1].as_ref())?.collect::<Result<_, _>>()?;
    if frames.len() < 2 {
        return Err("the input needs at least two frames".into());
    }
    let fps =
        (frames.len() - 1) as f64 / (frames[frames.len() - 1].pts_seconds - frames[0].pts_seconds);
    let total = (seconds * fps).round() as usize;
    let (w, h) = (frames[0].image.width(), frames[0].image.height());
    let mut writer = Mp4Writer::create(args[2].as_ref(), w, h, fps)?;
    // Forward then backward, so the robot does not jump at the seams.
    let cycle: Vec<usize> = (0..frames.len())
        .chain((1..frames.len() - 1).rev())
        .collect();
    for k in 0..total {
        writer.write(&frames[cycle[k % cycle.len()]].image)?;
    }
    let written = writer.finish()?;
    println!("{} frames at {fps:.2} fps", written.frames);
    Ok(())
}
