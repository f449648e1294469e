//! End-to-end throughput of `localize` on a video: decode, detect, localize (bench/localize.sh).
//!   cargo run --release -p tagtrail-localize --example localize_throughput [--features ffmpeg] -- \
//!       VIDEO CAMERA.yml LAYOUT_TOML_OR_BUILTIN [--fixed] [--ffmpeg [THREADS]]
//!       [--json TRACE.json] [--csv FRAMES.csv]
//! Prints frames, seconds and frames per second, then the heap: its peak, what is live at the
//! end (the trace) and how much it grew per frame after the first 1500 frames (counted by a
//! wrapper around the system allocator, so allocator slack and fragmentation are not in it;
//! peak RSS is `/usr/bin/time`'s business). `--json` writes the whole trace with every digit
//! (to compare runs byte for byte), `--csv` the rich CSV. The camera file is read with a tiny
//! parser of our own writer's YAML so that the example needs no I/O crate.

use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use tagtrail_geometry::{CameraModel, Distortion};
use tagtrail_localize::{FixedCameraConfig, LocalizeConfig, Observer, localize};
use tagtrail_video::{SourceOptions, VideoDecoder, open_source_with};

/// The system allocator, counting the bytes live and their peak.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(n: usize) {
    let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: AllocLayout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: AllocLayout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: AllocLayout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: AllocLayout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Notes the live heap when the run has done `at` frames.
struct HeapAt {
    at: u64,
    live: Option<usize>,
}
impl Observer for HeapAt {
    fn progress(&mut self, done: u64, _total: Option<u64>) {
        if done == self.at {
            self.live = Some(LIVE.load(Ordering::Relaxed));
        }
    }
}

fn arg_after<'a>(args: &'a [String], key: &str) -> Option<&'a String> {
    args.iter()
        .position(|a| a == key)
        .and_then(|i| args.get(i + 1))
}

fn numbers_after(text: &str, key: &str) -> Vec<f64> {
    let start = text.find(key).expect("key in camera file");
    let rest = &text[start..];
    let open = rest.find('[').expect("matrix data");
    let close = rest.find(']').expect("matrix end");
    rest[open + 1..close]
        .split(',')
        .map(|v| v.trim().parse().expect("a number"))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err(
            "usage: localize_throughput VIDEO CAMERA.yml LAYOUT [--fixed] [--ffmpeg [THREADS]]"
                .into(),
        );
    }
    let text = std::fs::read_to_string(&args[2])?;
    let k = numbers_after(&text, "camera_matrix");
    let d = numbers_after(&text, "distortion_coefficients");
    let size = |key: &str| -> u32 {
        let line = text
            .lines()
            .find(|l| l.starts_with(key))
            .expect("image size");
        line.split(':').nth(1).unwrap().trim().parse().unwrap()
    };
    let camera = CameraModel::new(
        size("image_width"),
        size("image_height"),
        k[0],
        k[4],
        k[2],
        k[5],
        Distortion::from_opencv_coefficients(&d)?,
    )?;
    let layout = match tagtrail_markers::builtin::by_name(&args[3]) {
        Some(l) => l,
        None => tagtrail_markers::Layout::from_toml_str(&std::fs::read_to_string(&args[3])?)?,
    };
    let fixed = args.iter().any(|a| a == "--fixed");
    let mut options = SourceOptions::default();
    if let Some(i) = args.iter().position(|a| a == "--ffmpeg") {
        options.decoder = VideoDecoder::Ffmpeg;
        options.ffmpeg_threads = args.get(i + 1).and_then(|t| t.parse().ok()).unwrap_or(1);
    } else {
        options.decoder = VideoDecoder::OpenH264;
    }
    let config = LocalizeConfig {
        fixed_camera: fixed.then(FixedCameraConfig::default),
        ..Default::default()
    };
    let mut source = open_source_with(args[1].as_ref(), &options)?;
    let mut heap = HeapAt {
        at: 1500,
        live: None,
    };
    let t = Instant::now();
    let trace = localize(&mut *source, &layout, &camera, &config, &mut heap)?;
    let secs = t.elapsed().as_secs_f64();
    let live_end = LIVE.load(Ordering::Relaxed);
    let [ok, ..] = trace.status_counts();
    println!(
        "{} frames ({ok} ok, {} windowed) in {secs:.2} s: {:.1} frames/s",
        trace.records.len(),
        trace.windowed_frames,
        trace.records.len() as f64 / secs
    );
    let mb = |b: usize| b as f64 / 1e6;
    print!(
        "heap: peak {:.1} MB, live at the end {:.1} MB (records {} B each)",
        mb(PEAK.load(Ordering::Relaxed)),
        mb(live_end),
        std::mem::size_of::<tagtrail_localize::FrameRecord>()
    );
    match heap.live {
        Some(at) if trace.records.len() > 1500 => println!(
            ", {:.0} bytes/frame after frame 1500",
            (live_end as f64 - at as f64) / (trace.records.len() - 1500) as f64
        ),
        _ => println!(),
    }
    if let Some(path) = arg_after(&args, "--json") {
        std::fs::write(path, serde_json::to_string(&trace)?)?;
    }
    if let Some(path) = arg_after(&args, "--csv") {
        std::fs::write(path, tagtrail_localize::report::rich_csv(&trace))?;
    }
    Ok(())
}
