//! The sample table (`stbl`) of a track flattened to one entry per sample: where its bytes are,
//! when it is decoded and when it is shown. Built once per file from the boxes in memory, in time
//! linear in the number of samples, with every count and offset checked.

use crate::bmff::{BoxRef, Reader, find};

/// One coded picture (an MP4 "sample") of the video track.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Sample {
    /// Byte offset in the file.
    pub(crate) offset: u64,
    /// Length in bytes.
    pub(crate) size: u32,
    /// Decode time in media timescale units (sum of the `stts` deltas before it).
    pub(crate) dts: i64,
    /// Composition (presentation) time in media timescale units: `dts` plus the `ctts` offset.
    pub(crate) cts: i64,
    /// A sync sample (an IDR picture) where decoding can start.
    pub(crate) sync: bool,
}

/// Flattens the children of an `stbl` box. The error names the box that is wrong.
pub(crate) fn build(stbl: &[BoxRef<'_>]) -> Result<Vec<Sample>, String> {
    let sizes = sample_sizes(stbl)?;
    let n = sizes.len();
    let offsets = sample_offsets(stbl, &sizes)?;
    let dts = decode_times(stbl, n)?;
    let cts_offsets = composition_offsets(stbl, n)?;
    let sync = sync_flags(stbl, n)?;
    Ok((0..n)
        .map(|i| Sample {
            offset: offsets[i],
            size: sizes[i],
            dts: dts[i],
            cts: dts[i].saturating_add(cts_offsets[i] as i64),
            sync: sync[i],
        })
        .collect())
}

fn sample_sizes(stbl: &[BoxRef<'_>]) -> Result<Vec<u32>, String> {
    if let Some(stsz) = find(stbl, b"stsz") {
        let mut r = Reader::new(stsz.payload, "stsz");
        r.version_flags()?;
        let fixed = r.u32()?;
        if fixed != 0 {
            let n = r.u32()? as usize;
            // A fixed size with a huge count would allocate unboundedly; real video never has
            // more samples than bytes in its file, and 2^28 is ~100 days at 30 fps.
            if n > 1 << 28 {
                return Err(format!("stsz claims {n} samples"));
            }
            return Ok(vec![fixed; n]);
        }
        let n = r.count(4)?;
        return (0..n).map(|_| r.u32()).collect();
    }
    if let Some(stz2) = find(stbl, b"stz2") {
        let mut r = Reader::new(stz2.payload, "stz2");
        r.version_flags()?;
        r.skip(3)?;
        let field = r.u8()?;
        let n = r.u32()? as usize;
        let bytes = match field {
            4 => n.div_ceil(2),
            8 => n,
            16 => n.checked_mul(2).ok_or("stz2 count overflows")?,
            other => return Err(format!("stz2 has field size {other}, expected 4, 8 or 16")),
        };
        let data = r.bytes(bytes)?;
        return Ok((0..n)
            .map(|i| match field {
                4 => (data[i / 2] >> if i % 2 == 0 { 4 } else { 0 } & 0xf) as u32,
                8 => data[i] as u32,
                _ => u16::from_be_bytes([data[2 * i], data[2 * i + 1]]) as u32,
            })
            .collect());
    }
    Err("video track has no sample size table (stsz/stz2)".into())
}

fn chunk_offsets(stbl: &[BoxRef<'_>]) -> Result<Vec<u64>, String> {
    if let Some(stco) = find(stbl, b"stco") {
        let mut r = Reader::new(stco.payload, "stco");
        r.version_flags()?;
        let n = r.count(4)?;
        return (0..n).map(|_| r.u32().map(u64::from)).collect();
    }
    if let Some(co64) = find(stbl, b"co64") {
        let mut r = Reader::new(co64.payload, "co64");
        r.version_flags()?;
        let n = r.count(8)?;
        return (0..n).map(|_| r.u64()).collect();
    }
    Err("video track has no chunk offset table (stco/co64)".into())
}

/// Walks chunks and the sample-to-chunk runs to place each sample in the file.
fn sample_offsets(stbl: &[BoxRef<'_>], sizes: &[u32]) -> Result<Vec<u64>, String> {
    let chunks = chunk_offsets(stbl)?;
    let stsc = find(stbl, b"stsc").ok_or("video track has no sample-to-chunk table (stsc)")?;
    let mut r = Reader::new(stsc.payload, "stsc");
    r.version_flags()?;
    let n_runs = r.count(12)?;
    let mut runs = Vec::with_capacity(n_runs);
    for k in 0..n_runs {
        let first_chunk = r.u32()? as u64;
        let per_chunk = r.u32()? as u64;
        r.u32()?; // sample_description_index: one description is all we read
        let previous = runs.last().map_or(0, |&(f, _)| f);
        if first_chunk == 0 || first_chunk <= previous || per_chunk == 0 {
            return Err(format!(
                "stsc run {k} is invalid (first chunk {first_chunk}, {per_chunk} samples per chunk)"
            ));
        }
        runs.push((first_chunk, per_chunk));
    }
    let mut offsets = Vec::with_capacity(sizes.len());
    let mut run = 0usize;
    'chunks: for (c, &chunk_offset) in chunks.iter().enumerate() {
        let chunk_number = c as u64 + 1;
        while run + 1 < runs.len() && runs[run + 1].0 <= chunk_number {
            run += 1;
        }
        let Some(&(first, per_chunk)) = runs.get(run) else {
            break;
        };
        if first > chunk_number {
            return Err(format!("stsc does not cover chunk {chunk_number}"));
        }
        let mut at = chunk_offset;
        for _ in 0..per_chunk {
            let i = offsets.len();
            let Some(&size) = sizes.get(i) else {
                break 'chunks;
            };
            offsets.push(at);
            at = at
                .checked_add(size as u64)
                .ok_or_else(|| format!("sample {i} lies beyond 2^64 bytes"))?;
        }
    }
    if offsets.len() < sizes.len() {
        return Err(format!(
            "chunk tables (stco/stsc) place only {} of {} samples",
            offsets.len(),
            sizes.len()
        ));
    }
    Ok(offsets)
}

fn decode_times(stbl: &[BoxRef<'_>], n: usize) -> Result<Vec<i64>, String> {
    let stts = find(stbl, b"stts").ok_or("video track has no time-to-sample table (stts)")?;
    let mut r = Reader::new(stts.payload, "stts");
    r.version_flags()?;
    let runs = r.count(8)?;
    let mut dts = Vec::with_capacity(n);
    let mut t = 0i64;
    for _ in 0..runs {
        let count = r.u32()?;
        let delta = r.u32()? as i64;
        for _ in 0..count {
            if dts.len() == n {
                break;
            }
            dts.push(t);
            t = t.saturating_add(delta);
        }
    }
    if dts.len() < n {
        return Err(format!("stts gives times for {} of {n} samples", dts.len()));
    }
    Ok(dts)
}

/// Composition offsets; samples past the end of `ctts` (a damaged table) get offset 0.
fn composition_offsets(stbl: &[BoxRef<'_>], n: usize) -> Result<Vec<i32>, String> {
    let mut out = Vec::with_capacity(n);
    if let Some(ctts) = find(stbl, b"ctts") {
        let mut r = Reader::new(ctts.payload, "ctts");
        // Version 0 offsets are unsigned by the letter of the standard, but writers store
        // negative ones there too; reading both versions as signed is what ffmpeg does.
        r.version_flags()?;
        let runs = r.count(8)?;
        for _ in 0..runs {
            let count = r.u32()?;
            let offset = r.i32()?;
            for _ in 0..count {
                if out.len() == n {
                    break;
                }
                out.push(offset);
            }
        }
    }
    out.resize(n, 0);
    Ok(out)
}

fn sync_flags(stbl: &[BoxRef<'_>], n: usize) -> Result<Vec<bool>, String> {
    let Some(stss) = find(stbl, b"stss") else {
        return Ok(vec![true; n]); // no table: every sample is a sync sample
    };
    let mut r = Reader::new(stss.payload, "stss");
    r.version_flags()?;
    let count = r.count(4)?;
    let mut sync = vec![false; n];
    for _ in 0..count {
        let number = r.u32()? as usize;
        if let Some(flag) = number.checked_sub(1).and_then(|i| sync.get_mut(i)) {
            *flag = true;
        }
    }
    Ok(sync)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bmff::children;

    fn full_box(kind: &[u8; 4], body: &[u32]) -> Vec<u8> {
        let mut out = ((12 + 4 * body.len()) as u32).to_be_bytes().to_vec();
        out.extend_from_slice(kind);
        out.extend_from_slice(&[0; 4]);
        for v in body {
            out.extend_from_slice(&v.to_be_bytes());
        }
        out
    }

    #[test]
    fn chunks_runs_and_times() {
        // 5 samples in chunks of 2, 2, 1; B-frame style composition offsets.
        let mut stbl = Vec::new();
        stbl.extend(full_box(b"stsz", &[0, 5, 10, 20, 30, 40, 50]));
        stbl.extend(full_box(b"stco", &[3, 1000, 2000, 3000]));
        stbl.extend(full_box(b"stsc", &[2, 1, 2, 1, 3, 1, 1]));
        stbl.extend(full_box(b"stts", &[1, 5, 100]));
        stbl.extend(full_box(b"ctts", &[3, 2, 200, 1, (-100i32) as u32, 2, 0]));
        stbl.extend(full_box(b"stss", &[1, 1]));
        let kids = children(&stbl).unwrap();
        let s = build(&kids).unwrap();
        let offsets: Vec<u64> = s.iter().map(|s| s.offset).collect();
        assert_eq!(offsets, [1000, 1010, 2000, 2030, 3000]);
        let cts: Vec<i64> = s.iter().map(|s| s.cts).collect();
        assert_eq!(cts, [200, 300, 100, 300, 400]);
        assert!(s[0].sync && !s[1].sync);
    }

    #[test]
    fn short_tables_are_errors() {
        let mut stbl = Vec::new();
        stbl.extend(full_box(b"stsz", &[0, 3, 10, 20, 30]));
        stbl.extend(full_box(b"stco", &[1, 1000]));
        stbl.extend(full_box(b"stsc", &[1, 1, 2, 1]));
        stbl.extend(full_box(b"stts", &[1, 3, 100]));
        let kids = children(&stbl).unwrap();
        let err = build(&kids).unwrap_err();
        assert!(err.contains("2 of 3"), "{err}");
    }
}
