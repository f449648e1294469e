//! The movie header (`moov`): finds the video track and reads its codec, timescale, edit list
//! and sample table. MP4 and QuickTime MOV share this layout.

use crate::avcc::AvcConfig;
use crate::bmff::{BoxRef, FourCc, Reader, children, find, fourcc_str};
use crate::sample_table::{self, Sample};

/// The first video track of a file, ready to be decoded.
#[derive(Debug)]
pub(crate) struct VideoTrack {
    /// Sample entry code: `avc1`/`avc3` for H.264.
    pub(crate) codec: FourCc,
    /// Coded size from the sample entry, in pixels.
    pub(crate) width: u16,
    /// Coded size from the sample entry, in pixels.
    pub(crate) height: u16,
    /// Parameter sets and NAL length size (H.264 only).
    pub(crate) avc: Option<AvcConfig>,
    /// Media timescale: units of `Sample::dts`/`cts` per second.
    pub(crate) timescale: u32,
    /// Which part of the media is presented, from the edit list.
    pub(crate) edit: Edit,
    /// Every sample in decode order.
    pub(crate) samples: Vec<Sample>,
}

/// The presented part of the media, from the track's edit list (`edts/elst`).
///
/// Only a leading empty edit (a delay) and the first media edit are used; later edits (a
/// re-cut timeline, rare outside editing software) are not applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Edit {
    /// Seconds of nothing before the media starts (leading empty edits).
    pub(crate) delay_seconds: f64,
    /// Media time (media timescale) shown at `delay_seconds`.
    pub(crate) media_start: i64,
    /// Media time (media timescale) where the presentation stops, if the edit says.
    pub(crate) media_end: Option<i64>,
}

impl Edit {
    /// No edit list: the media plays from time 0 to its end.
    const NONE: Edit = Edit {
        delay_seconds: 0.0,
        media_start: 0,
        media_end: None,
    };
}

/// What was found in `moov`.
#[derive(Debug)]
pub(crate) enum MoovContent {
    /// A video track (the first one).
    Video(VideoTrack),
    /// No video track; the number of other tracks.
    NoVideo(usize),
}

/// Parses a `moov` payload. Errors say which box is damaged.
pub(crate) fn parse(moov: &[u8]) -> Result<MoovContent, String> {
    let boxes = children(moov)?;
    let movie_timescale = match find(&boxes, b"mvhd") {
        Some(mvhd) => {
            let mut r = Reader::new(mvhd.payload, "mvhd");
            let (version, _) = r.version_flags()?;
            r.skip(if version == 1 { 16 } else { 8 })?; // creation, modification times
            r.u32()?
        }
        None => return Err("moov has no movie header (mvhd)".into()),
    };
    let traks: Vec<_> = boxes.iter().filter(|b| &b.kind == b"trak").collect();
    for trak in &traks {
        let kids = children(trak.payload)?;
        let mdia = find(&kids, b"mdia").ok_or("trak has no media box (mdia)")?;
        let mdia = children(mdia.payload)?;
        if handler(&mdia)? == *b"vide" {
            return Ok(MoovContent::Video(video_track(
                &kids,
                &mdia,
                movie_timescale,
            )?));
        }
    }
    Ok(MoovContent::NoVideo(traks.len()))
}

fn handler(mdia: &[BoxRef<'_>]) -> Result<FourCc, String> {
    let hdlr = find(mdia, b"hdlr").ok_or("mdia has no handler box (hdlr)")?;
    let mut r = Reader::new(hdlr.payload, "hdlr");
    r.version_flags()?;
    r.skip(4)?; // pre_defined (QuickTime: component type)
    r.fourcc()
}

fn video_track(
    trak: &[BoxRef<'_>],
    mdia: &[BoxRef<'_>],
    movie_timescale: u32,
) -> Result<VideoTrack, String> {
    let mdhd = find(mdia, b"mdhd").ok_or("video track has no media header (mdhd)")?;
    let mut r = Reader::new(mdhd.payload, "mdhd");
    let (version, _) = r.version_flags()?;
    r.skip(if version == 1 { 16 } else { 8 })?;
    let timescale = r.u32()?;
    if timescale == 0 {
        return Err("video track has timescale 0".into());
    }
    let minf = find(mdia, b"minf").ok_or("video track has no media information (minf)")?;
    let minf = children(minf.payload)?;
    let stbl = find(&minf, b"stbl").ok_or("video track has no sample table (stbl)")?;
    let stbl = children(stbl.payload)?;
    let (codec, width, height, avc) = sample_entry(&stbl)?;
    let edit = match find(trak, b"edts") {
        Some(edts) => match find(&children(edts.payload)?, b"elst") {
            Some(elst) => edit_list(elst.payload, movie_timescale, timescale)?,
            None => Edit::NONE,
        },
        None => Edit::NONE,
    };
    let samples = if is_h264(codec) {
        sample_table::build(&stbl)?
    } else {
        Vec::new() // not decodable anyway; the caller reports the codec
    };
    Ok(VideoTrack {
        codec,
        width,
        height,
        avc,
        timescale,
        edit,
        samples,
    })
}

pub(crate) fn is_h264(codec: FourCc) -> bool {
    matches!(&codec, b"avc1" | b"avc3")
}

/// The first sample description: codec code, coded size and, for H.264, the `avcC` record
/// (searched among all child boxes, since writers put `pasp`/`colr`/`btrt` before it too).
type SampleEntry = (FourCc, u16, u16, Option<AvcConfig>);

fn sample_entry(stbl: &[BoxRef<'_>]) -> Result<SampleEntry, String> {
    let stsd = find(stbl, b"stsd").ok_or("video track has no sample description (stsd)")?;
    let mut r = Reader::new(stsd.payload, "stsd");
    r.version_flags()?;
    if r.u32()? == 0 {
        return Err("stsd has no sample description".into());
    }
    let rest = r.bytes(r.remaining())?;
    let entry = *children(rest)?
        .first()
        .ok_or("stsd has no sample description")?;
    let mut e = Reader::new(entry.payload, "visual sample entry");
    // 6 reserved + data reference index, then 16 bytes of pre_defined/reserved (QuickTime:
    // version, revision, vendor, temporal and spatial quality).
    e.skip(8 + 16)?;
    let width = e.u16()?;
    let height = e.u16()?;
    // resolutions (8), reserved (4), frame count (2), compressor name (32), depth (2),
    // pre_defined (2): 50 bytes, then the child boxes.
    e.skip(50)?;
    let avc = if is_h264(entry.kind) {
        let kids = children(e.bytes(e.remaining())?)?;
        match find(&kids, b"avcC") {
            Some(avcc) => Some(AvcConfig::parse(avcc.payload)?),
            // avc3 may carry its parameter sets in-band only; avc1 must have avcC.
            None if &entry.kind == b"avc3" => None,
            None => return Err("avc1 sample entry has no avcC box".into()),
        }
    } else {
        None
    };
    Ok((entry.kind, width, height, avc))
}

fn edit_list(payload: &[u8], movie_timescale: u32, media_timescale: u32) -> Result<Edit, String> {
    let mut r = Reader::new(payload, "elst");
    let (version, _) = r.version_flags()?;
    let n = r.count(if version == 1 { 20 } else { 12 })?;
    let mut edit = Edit::NONE;
    for _ in 0..n {
        let (duration, media_time) = if version == 1 {
            (r.u64()?, r.i64()?)
        } else {
            (r.u32()? as u64, r.i32()? as i64)
        };
        r.u32()?; // media rate: speed changes are not supported, 1.0 is assumed
        if media_time == -1 {
            if movie_timescale > 0 {
                edit.delay_seconds += duration as f64 / movie_timescale as f64;
            }
            continue;
        }
        edit.media_start = media_time;
        // A zero duration means "to the end of the media" in fragmented files.
        if duration > 0 && movie_timescale > 0 {
            let media = duration as f64 * media_timescale as f64 / movie_timescale as f64;
            edit.media_end = Some(media_time.saturating_add(media.round() as i64));
        }
        return Ok(edit);
    }
    Ok(edit)
}

/// Names a non-H.264 video codec and says what would decode it.
pub(crate) fn codec_hint(codec: FourCc) -> (String, &'static str) {
    let code = fourcc_str(codec);
    // With the ffmpeg feature, `open_source` falls back to FfmpegSource for these files.
    let other: &'static str = if cfg!(feature = "ffmpeg") {
        "is not read by Mp4Source (H.264 only); open it with FfmpegSource or open_source"
    } else {
        "is not supported by this build (H.264 only): build with the ffmpeg feature"
    };
    match &codec {
        b"hvc1" | b"hev1" | b"dvh1" | b"dvhe" => (
            format!("HEVC/H.265 ({code})"),
            if cfg!(feature = "ffmpeg") {
                "needs the ffmpeg feature's FfmpegSource (open_source picks it)"
            } else {
                "needs the ffmpeg feature (scripts/setup.sh --ffmpeg, then build with --features \
                 ffmpeg); or re-encode: ffmpeg -i IN -c:v libx264 -crf 12 OUT.mp4"
            },
        ),
        b"av01" => (format!("AV1 ({code})"), other),
        b"vp08" | b"vp09" => (format!("VP8/VP9 ({code})"), other),
        _ => (format!("'{code}'"), other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn elst(version: u8, entries: &[(u64, i64)]) -> Vec<u8> {
        let mut b = vec![version, 0, 0, 0];
        b.extend_from_slice(&(entries.len() as u32).to_be_bytes());
        for &(duration, media_time) in entries {
            if version == 1 {
                b.extend_from_slice(&duration.to_be_bytes());
                b.extend_from_slice(&media_time.to_be_bytes());
            } else {
                b.extend_from_slice(&(duration as u32).to_be_bytes());
                b.extend_from_slice(&(media_time as i32).to_be_bytes());
            }
            b.extend_from_slice(&0x1_0000u32.to_be_bytes());
        }
        b
    }

    #[test]
    fn edit_list_delay_start_and_end() {
        // Movie timescale 1000, media 30000: 0.5 s empty, then 2 s of media from 0.1 s.
        let e = edit_list(&elst(0, &[(500, -1), (2000, 3000)]), 1000, 30000).unwrap();
        assert_eq!(
            e,
            Edit {
                delay_seconds: 0.5,
                media_start: 3000,
                media_end: Some(63000)
            }
        );
        let e = edit_list(&elst(1, &[(0, 1001)]), 600, 24000).unwrap();
        assert_eq!((e.media_start, e.media_end), (1001, None));
        assert_eq!(edit_list(&elst(0, &[]), 600, 600).unwrap(), Edit::NONE);
        assert!(edit_list(&elst(0, &[(1, 1)])[..15], 600, 600).is_err());
    }

    #[test]
    fn hevc_is_named() {
        let (name, hint) = codec_hint(*b"hvc1");
        assert_eq!(name, "HEVC/H.265 (hvc1)");
        assert!(hint.starts_with("needs the ffmpeg feature"));
    }
}
