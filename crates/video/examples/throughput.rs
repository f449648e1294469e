//! Encode and decode speed at 1080p, single thread, at the phone-like default bitrate.
//!
//! Run: `cargo run -p tagtrail-video --release --example throughput [-- FRAMES [OUT.mp4]]`,
//! or `... -- --decode FILE` to time the decoders on an existing video. Add
//! `--features ffmpeg` to time FFmpeg too (1 thread, 2 threads, FFmpeg's choice).
//!
//! Frames are synthetic (moving gradient and squares plus sensor-like noise, so the encoder
//! spends bits as on camera footage); generating them is not timed. Give OUT.mp4 to keep the
//! file for `ffprobe`/OpenCV checks.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use tagtrail_image::GrayImage;
use tagtrail_video::{Frame, Mp4Source, Mp4Writer, VideoError};

const W: usize = 1920;
const H: usize = 1080;
const FPS: f64 = 30.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).peekable();
    if args.next_if(|a| a == "--decode").is_some() {
        let path = PathBuf::from(args.next().ok_or("--decode needs a FILE")?);
        return time_decoders(&path);
    }
    let frames: usize = match args.next() {
        Some(n) => n.parse()?,
        None => 150,
    };
    let keep = args.next().map(PathBuf::from);
    let dir = std::env::temp_dir().join(format!("tagtrail-throughput-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = keep.clone().unwrap_or_else(|| dir.join("throughput.mp4"));

    let mut writer = Mp4Writer::create(&path, W, H, FPS)?;
    let mut encode = Duration::ZERO;
    for i in 0..frames {
        let image = frame(i);
        let t = Instant::now();
        writer.write(&image)?;
        encode += t.elapsed();
    }
    let t = Instant::now();
    let written = writer.finish()?;
    encode += t.elapsed();

    let t = Instant::now();
    let mut decoded = 0usize;
    let mut psnr_sum = 0.0;
    let mut check = Duration::ZERO;
    for item in Mp4Source::open(&path)? {
        let f = item?;
        // Quality is checked on every 10th frame only, and its cost is subtracted.
        if f.index % 10 == 0 {
            let c = Instant::now();
            psnr_sum += psnr(&f.image, &frame(f.index as usize));
            check += c.elapsed();
        }
        decoded += 1;
    }
    let decode = t.elapsed() - check;

    println!("{W}x{H} @ {FPS} fps, {frames} frames, single thread, OpenH264");
    println!(
        "encode: {:7.1} fps  ({:.1} ms/frame) at {:.1} Mbit/s (target {:.1})",
        frames as f64 / encode.as_secs_f64(),
        encode.as_secs_f64() * 1000.0 / frames as f64,
        written.bitrate_bps / 1e6,
        tagtrail_video::DEFAULT_BITRATE_1080P30 as f64 / 1e6
    );
    println!(
        "decode: {:7.1} fps  ({:.1} ms/frame), {decoded} frames, mean PSNR {:.1} dB",
        decoded as f64 / decode.as_secs_f64(),
        decode.as_secs_f64() * 1000.0 / decoded.max(1) as f64,
        psnr_sum / decoded.div_ceil(10).max(1) as f64
    );
    println!("file: {} ({} bytes)", path.display(), written.bytes);
    time_decoders(&path)?;
    if keep.is_none() {
        std::fs::remove_dir_all(&dir)?;
    }
    Ok(())
}

/// Times every decoder of this build over the whole file (decode and conversion to gray).
fn time_decoders(path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    match Mp4Source::open(path) {
        Ok(source) => report("OpenH264, 1 thread", time(source)?),
        Err(e) => println!("decode OpenH264: {e}"),
    }
    #[cfg(feature = "ffmpeg")]
    for (label, threads) in [("1 thread", 1), ("2 threads", 2), ("auto threads", 0)] {
        let config = tagtrail_video::FfmpegConfig { threads };
        let source = tagtrail_video::FfmpegSource::open_with(path, config)?;
        report(&format!("FFmpeg, {label}"), time(source)?);
    }
    Ok(())
}

/// Frames decoded, wall time and process CPU time (the machine may be shared: CPU time says
/// what the decode costs, wall time what it achieved under the load there was).
fn time(
    source: impl Iterator<Item = Result<Frame, VideoError>>,
) -> Result<(usize, Duration, f64), VideoError> {
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let mut n = 0;
    for item in source {
        std::hint::black_box(item?);
        n += 1;
    }
    Ok((n, t.elapsed(), cpu_seconds() - cpu))
}

fn report(label: &str, (frames, wall, cpu): (usize, Duration, f64)) {
    println!(
        "decode {label:>20}: {:6.1} fps wall ({frames} frames in {:.2} s), {:6.1} fps per CPU second",
        frames as f64 / wall.as_secs_f64(),
        wall.as_secs_f64(),
        frames as f64 / cpu.max(1e-9)
    );
}

/// User + system CPU time of this process from /proc (Linux; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the parenthesised command name, from field 3 (state): utime and stime are
    // fields 14 and 15, in clock ticks (100 per second on Linux).
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// A 1080p test frame: moving gradient, two moving squares and deterministic noise of about
/// +-6 gray levels (a phone sensor at indoor light).
fn frame(i: usize) -> GrayImage {
    let mut data = vec![0u8; W * H];
    let mut rng = (i as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let side = 200;
    let (ax, bx) = ((9 * i) % (W - side), W - side - (6 * i) % (W - side));
    for y in 0..H {
        for x in 0..W {
            let g = ((x + y + 5 * i) % (2 * W)) as u32 * 170 / (2 * W) as u32;
            let mut v = 40 + g as i32;
            if (ax..ax + side).contains(&x) && (300..300 + side).contains(&y) {
                v = 15;
            }
            if (bx..bx + side).contains(&x) && (600..600 + side).contains(&y) {
                v = 240;
            }
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            v += (rng % 13) as i32 - 6;
            data[y * W + x] = v.clamp(0, 255) as u8;
        }
    }
    GrayImage::from_vec(W, H, data).expect("size matches")
}

fn psnr(a: &GrayImage, b: &GrayImage) -> f64 {
    let mse = a
        .as_bytes()
        .iter()
        .zip(b.as_bytes())
        .map(|(&p, &q)| (p as f64 - q as f64).powi(2))
        .sum::<f64>()
        / a.as_bytes().len() as f64;
    10.0 * (255.0f64 * 255.0 / mse.max(1e-12)).log10()
}
