//! Prints what `open_source` sees in a video file or image folder: size, frame count,
//! timestamps and the error that ended it, if any.
//!
//! Run: `cargo run -p tagtrail-video --release --example probe -- [--ffmpeg | --openh264]
//! PATH [RAW_GRAY_OUT]` (`--ffmpeg` needs `--features ffmpeg`; the default is `open_source`'s
//! automatic choice).
//!
//! With RAW_GRAY_OUT, every frame's gray pixels are appended to that file (compare with
//! `ffmpeg -i PATH -f rawvideo -pix_fmt gray OUT`).

use std::io::Write;
use std::path::PathBuf;

use tagtrail_video::{SourceOptions, VideoDecoder, open_source_with};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).peekable();
    let mut options = SourceOptions::default();
    while let Some(flag) = args.next_if(|a| a.starts_with("--")) {
        options.decoder = match flag.as_str() {
            "--ffmpeg" => VideoDecoder::Ffmpeg,
            "--openh264" => VideoDecoder::OpenH264,
            other => return Err(format!("unknown option {other}").into()),
        };
    }
    let usage = "usage: probe [--ffmpeg | --openh264] PATH [RAW_GRAY_OUT]";
    let path = PathBuf::from(args.next().ok_or(usage)?);
    let mut raw = args.next().map(std::fs::File::create).transpose()?;
    let source = open_source_with(&path, &options)?;
    // Errors (a closed pipe too) end the program instead of panicking inside println!.
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "{}: {:?} px, {:?} frames expected",
        path.display(),
        source.dimensions(),
        source.frame_count()
    )?;
    let mut last = None;
    for item in source {
        match item {
            Ok(frame) => {
                if frame.index < 5 {
                    writeln!(
                        stdout,
                        "frame {:5}  pts {:.6} s",
                        frame.index, frame.pts_seconds
                    )?;
                }
                if let Some(out) = raw.as_mut() {
                    out.write_all(frame.image.as_bytes())?;
                }
                last = Some((frame.index, frame.pts_seconds));
            }
            Err(e) => writeln!(stdout, "error: {e}")?,
        }
    }
    if let Some((index, pts)) = last {
        writeln!(
            stdout,
            "last  {index:5}  pts {pts:.6} s ({} frames)",
            index + 1
        )?;
    }
    Ok(())
}
