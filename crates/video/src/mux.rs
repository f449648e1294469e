//! Writes the MP4 header for one H.264 video track: `ftyp` and a `moov` whose sample table
//! points into an `mdat` that follows it ("fast start" layout, index first). With the index at
//! the front, a file cut short still plays up to the cut.

/// What the header describes.
#[derive(Debug)]
pub(crate) struct TrackHeader<'a> {
    /// Frame size in pixels.
    pub(crate) width: u16,
    /// Frame size in pixels.
    pub(crate) height: u16,
    /// Timestamp units per second.
    pub(crate) timescale: u32,
    /// Runs of `(sample count, duration)` in timescale units (the `stts` table).
    pub(crate) durations: &'a [(u32, u32)],
    /// Size of each sample in bytes, in decode order.
    pub(crate) sizes: &'a [u32],
    /// 1-based numbers of the sync (IDR) samples.
    pub(crate) sync: &'a [u32],
    /// The `avcC` payload.
    pub(crate) avcc: &'a [u8],
}

/// `ftyp` + `moov` + the `mdat` header, ready to be followed by the sample bytes in order.
pub(crate) fn header(track: &TrackHeader<'_>) -> Vec<u8> {
    let payload: u64 = track.sizes.iter().map(|&s| s as u64).sum();
    let mdat_header_len: u64 = if payload + 8 <= u32::MAX as u64 {
        8
    } else {
        16
    };
    let ftyp = ftyp();
    // Offsets are 32-bit (stco) unless the file passes 4 GiB (co64); the moov size, and so the
    // data offset, depends on that choice, hence the trial run.
    let trial = moov(track, 0, false).len() as u64;
    let co64 = ftyp.len() as u64 + trial + mdat_header_len + payload > u32::MAX as u64;
    let moov_len = moov(track, 0, co64).len() as u64;
    let data_start = ftyp.len() as u64 + moov_len + mdat_header_len;
    let mut out = ftyp;
    out.extend(moov(track, data_start, co64));
    if mdat_header_len == 8 {
        out.extend_from_slice(&((payload + 8) as u32).to_be_bytes());
        out.extend_from_slice(b"mdat");
    } else {
        out.extend_from_slice(&1u32.to_be_bytes());
        out.extend_from_slice(b"mdat");
        out.extend_from_slice(&(payload + 16).to_be_bytes());
    }
    out
}

fn boxed(kind: &[u8; 4], body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + 8);
    out.extend_from_slice(&((body.len() + 8) as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(body);
    out
}

fn full(kind: &[u8; 4], version: u8, flags: u32, body: &[u8]) -> Vec<u8> {
    let mut b = ((version as u32) << 24 | flags).to_be_bytes().to_vec();
    b.extend_from_slice(body);
    boxed(kind, &b)
}

fn u16s(values: &[u16]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_be_bytes()).collect()
}

fn u32s(values: &[u32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_be_bytes()).collect()
}

/// The identity transform of `mvhd`/`tkhd` (16.16 and 2.30 fixed point).
const MATRIX: [u32; 9] = [0x1_0000, 0, 0, 0, 0x1_0000, 0, 0, 0, 0x4000_0000];

fn ftyp() -> Vec<u8> {
    let mut body = b"isom".to_vec();
    body.extend_from_slice(&0x200u32.to_be_bytes());
    body.extend_from_slice(b"isomiso2avc1mp41");
    boxed(b"ftyp", &body)
}

/// Version 0 times when they fit in 32 bits, else version 1 (64-bit).
fn times(duration: u64, extra_before_duration: &[u8]) -> (u8, Vec<u8>) {
    let mut b = Vec::new();
    if let Ok(d) = u32::try_from(duration) {
        b.extend_from_slice(&[0; 8]); // creation, modification: unknown
        b.extend_from_slice(extra_before_duration);
        b.extend_from_slice(&d.to_be_bytes());
        (0, b)
    } else {
        b.extend_from_slice(&[0; 16]);
        b.extend_from_slice(extra_before_duration);
        b.extend_from_slice(&duration.to_be_bytes());
        (1, b)
    }
}

fn moov(track: &TrackHeader<'_>, data_start: u64, co64: bool) -> Vec<u8> {
    let duration: u64 = track
        .durations
        .iter()
        .map(|&(n, d)| n as u64 * d as u64)
        .sum();
    let (v, mut mvhd) = times(duration, &track.timescale.to_be_bytes());
    mvhd.extend_from_slice(&0x1_0000u32.to_be_bytes()); // rate 1.0
    mvhd.extend_from_slice(&0x100u16.to_be_bytes()); // volume 1.0
    mvhd.extend_from_slice(&[0; 10]);
    mvhd.extend(u32s(&MATRIX));
    mvhd.extend_from_slice(&[0; 24]);
    mvhd.extend_from_slice(&2u32.to_be_bytes()); // next track id
    let mut out = full(b"mvhd", v, 0, &mvhd);
    out.extend(trak(track, duration, data_start, co64));
    boxed(b"moov", &out)
}

fn trak(track: &TrackHeader<'_>, duration: u64, data_start: u64, co64: bool) -> Vec<u8> {
    // Track id 1, then reserved; the movie and the media share one timescale.
    let (v, mut tkhd) = times(duration, &[0, 0, 0, 1, 0, 0, 0, 0]);
    tkhd.extend_from_slice(&[0; 8]);
    tkhd.extend(u16s(&[0, 0, 0, 0])); // layer, alternate group, volume (video: 0), reserved
    tkhd.extend(u32s(&MATRIX));
    tkhd.extend(u32s(&[
        (track.width as u32) << 16,
        (track.height as u32) << 16,
    ]));
    let mut body = full(b"tkhd", v, 0b11, &tkhd); // enabled, in movie
    body.extend(mdia(track, duration, data_start, co64));
    boxed(b"trak", &body)
}

fn mdia(track: &TrackHeader<'_>, duration: u64, data_start: u64, co64: bool) -> Vec<u8> {
    let (v, mut mdhd) = times(duration, &track.timescale.to_be_bytes());
    mdhd.extend(u16s(&[0x55c4, 0])); // language "und", pre_defined
    let mut body = full(b"mdhd", v, 0, &mdhd);
    let mut hdlr = vec![0; 4];
    hdlr.extend_from_slice(b"vide");
    hdlr.extend_from_slice(&[0; 12]);
    hdlr.extend_from_slice(b"VideoHandler\0");
    body.extend(full(b"hdlr", 0, 0, &hdlr));
    let mut minf = full(b"vmhd", 0, 1, &u16s(&[0, 0, 0, 0]));
    let dref = [1u32.to_be_bytes().to_vec(), full(b"url ", 0, 1, &[])].concat();
    minf.extend(boxed(b"dinf", &full(b"dref", 0, 0, &dref)));
    minf.extend(stbl(track, data_start, co64));
    body.extend(boxed(b"minf", &minf));
    boxed(b"mdia", &body)
}

fn stbl(track: &TrackHeader<'_>, data_start: u64, co64: bool) -> Vec<u8> {
    let n = track.sizes.len() as u32;
    let mut body = full(
        b"stsd",
        0,
        0,
        &[1u32.to_be_bytes().to_vec(), avc1(track)].concat(),
    );
    let mut stts = (track.durations.len() as u32).to_be_bytes().to_vec();
    for &(count, delta) in track.durations {
        stts.extend(u32s(&[count, delta]));
    }
    body.extend(full(b"stts", 0, 0, &stts));
    if track.sync.len() < track.sizes.len() {
        let mut stss = (track.sync.len() as u32).to_be_bytes().to_vec();
        stss.extend(u32s(track.sync));
        body.extend(full(b"stss", 0, 0, &stss));
    }
    // One sample per chunk: simple, and what most video-only muxers do.
    body.extend(full(b"stsc", 0, 0, &u32s(&[1, 1, 1, 1])));
    let mut stsz = u32s(&[0, n]);
    stsz.extend(u32s(track.sizes));
    body.extend(full(b"stsz", 0, 0, &stsz));
    let mut offsets = n.to_be_bytes().to_vec();
    let mut at = data_start;
    for &size in track.sizes {
        if co64 {
            offsets.extend_from_slice(&at.to_be_bytes());
        } else {
            offsets.extend_from_slice(&(at as u32).to_be_bytes());
        }
        at += size as u64;
    }
    body.extend(full(if co64 { b"co64" } else { b"stco" }, 0, 0, &offsets));
    boxed(b"stbl", &body)
}

fn avc1(track: &TrackHeader<'_>) -> Vec<u8> {
    let mut b = vec![0; 6];
    b.extend(u16s(&[1])); // data reference index
    b.extend_from_slice(&[0; 16]);
    b.extend(u16s(&[track.width, track.height]));
    b.extend(u32s(&[0x48_0000, 0x48_0000, 0])); // 72 dpi, 72 dpi, reserved
    b.extend(u16s(&[1])); // frames per sample
    let mut name = [0u8; 32];
    let label = b"tagtrail OpenH264";
    name[0] = label.len() as u8;
    name[1..=label.len()].copy_from_slice(label);
    b.extend_from_slice(&name);
    b.extend(u16s(&[0x18, 0xffff])); // depth 24, pre_defined -1
    b.extend(boxed(b"avcC", track.avcc));
    boxed(b"avc1", &b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bmff::children;

    #[test]
    fn header_parses_back() {
        let track = TrackHeader {
            width: 64,
            height: 48,
            timescale: 30000,
            durations: &[(3, 1000)],
            sizes: &[100, 50, 60],
            sync: &[1],
            avcc: &[
                1, 66, 0xc0, 30, 0xff, 0xe1, 0, 4, 0x67, 66, 0xc0, 30, 1, 0, 2, 0x68, 0xce,
            ],
        };
        let bytes = header(&track);
        let top = children(&bytes[..bytes.len() - 8]).unwrap();
        assert_eq!(&top[0].kind, b"ftyp");
        assert_eq!(&top[1].kind, b"moov");
        let content = crate::moov::parse(top[1].payload).unwrap();
        let crate::moov::MoovContent::Video(v) = content else {
            panic!("no video track");
        };
        assert_eq!((v.width, v.height, v.timescale), (64, 48, 30000));
        let offsets: Vec<u64> = v.samples.iter().map(|s| s.offset).collect();
        let start = bytes.len() as u64;
        assert_eq!(offsets, [start, start + 100, start + 150]);
        assert_eq!(v.samples[2].dts, 2000);
        assert!(v.samples[0].sync && !v.samples[1].sync);
    }
}
