//! The two ways of framing H.264 NAL units. MP4 samples use AVCC framing (each NAL unit prefixed
//! by its length, 1, 2 or 4 bytes big-endian); decoders such as OpenH264 and encoders' output use
//! Annex B (each NAL unit preceded by a `00 00 00 01` start code). This converts both ways.

/// The four-byte Annex B start code.
pub(crate) const START_CODE: [u8; 4] = [0, 0, 0, 1];

/// NAL unit types (H.264 Table 7-1) this crate looks at.
pub(crate) const NAL_IDR: u8 = 5;
/// Sequence parameter set.
pub(crate) const NAL_SPS: u8 = 7;
/// Picture parameter set.
pub(crate) const NAL_PPS: u8 = 8;

/// The type of a NAL unit from its header byte.
pub(crate) fn nal_type(nal: &[u8]) -> u8 {
    nal.first().map_or(0, |b| b & 0x1f)
}

/// Appends the NAL units of one AVCC-framed sample to `out` in Annex B framing. Fails (without
/// panicking) when a length prefix runs past the end of the sample.
pub(crate) fn avcc_to_annexb(
    sample: &[u8],
    length_size: usize,
    out: &mut Vec<u8>,
) -> Result<(), String> {
    let mut pos = 0usize;
    while pos < sample.len() {
        if sample.len() - pos < length_size {
            return Err(format!(
                "NAL length prefix at sample byte {pos} is cut off ({} of {length_size} bytes)",
                sample.len() - pos
            ));
        }
        let len = sample[pos..pos + length_size]
            .iter()
            .fold(0usize, |acc, &b| acc << 8 | b as usize);
        pos += length_size;
        if len > sample.len() - pos {
            return Err(format!(
                "NAL unit at sample byte {} declares {len} bytes but the sample has {} left",
                pos - length_size,
                sample.len() - pos
            ));
        }
        out.extend_from_slice(&START_CODE);
        out.extend_from_slice(&sample[pos..pos + len]);
        pos += len;
    }
    Ok(())
}

/// Appends parameter sets (SPS, PPS) in Annex B framing, as a decoder needs them before the
/// first sample: MP4 keeps them in the `avcC` box, not in the samples.
pub(crate) fn push_parameter_sets(sets: &[Vec<u8>], out: &mut Vec<u8>) {
    for set in sets {
        out.extend_from_slice(&START_CODE);
        out.extend_from_slice(set);
    }
}

/// Splits an Annex B byte stream into NAL units (start codes of 3 or 4 bytes removed).
pub(crate) fn split_annexb(stream: &[u8]) -> Vec<&[u8]> {
    let mut starts = Vec::new();
    let mut i = 0usize;
    while i + 3 <= stream.len() {
        if stream[i] == 0 && stream[i + 1] == 0 && stream[i + 2] == 1 {
            starts.push((i, i + 3));
            i += 3;
        } else {
            i += 1;
        }
    }
    let mut nals = Vec::with_capacity(starts.len());
    for (k, &(_, begin)) in starts.iter().enumerate() {
        let mut end = starts.get(k + 1).map_or(stream.len(), |&(code, _)| code);
        // A 4-byte start code's leading zero belongs to the next code, not to this NAL unit
        // (trailing zero bytes are never part of a NAL unit's payload).
        while end > begin && stream[end - 1] == 0 {
            end -= 1;
        }
        if end > begin {
            nals.push(&stream[begin..end]);
        }
    }
    nals
}

/// Appends one NAL unit with a 4-byte length prefix (AVCC framing).
pub(crate) fn push_avcc(nal: &[u8], out: &mut Vec<u8>) -> Result<(), String> {
    let len = u32::try_from(nal.len()).map_err(|_| "NAL unit larger than 4 GiB".to_string())?;
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(nal);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avcc_round_trip() {
        let nals: [&[u8]; 3] = [&[0x65, 1, 2, 3], &[0x41, 0, 0, 3, 9], &[0x06, 5]];
        let mut avcc = Vec::new();
        for n in nals {
            push_avcc(n, &mut avcc).unwrap();
        }
        let mut annexb = Vec::new();
        avcc_to_annexb(&avcc, 4, &mut annexb).unwrap();
        assert_eq!(split_annexb(&annexb), nals);
        assert_eq!(nal_type(nals[0]), NAL_IDR);
    }

    #[test]
    fn damaged_lengths_are_errors() {
        let mut out = Vec::new();
        assert!(avcc_to_annexb(&[0, 0, 0, 9, 1, 2], 4, &mut out).is_err());
        assert!(avcc_to_annexb(&[0, 0], 4, &mut out).is_err());
        assert!(avcc_to_annexb(&[2, 7, 7, 1, 5], 1, &mut out).is_ok());
    }

    #[test]
    fn three_and_four_byte_start_codes() {
        let stream = [0, 0, 0, 1, 0x67, 1, 0, 0, 1, 0x68, 2, 0, 0, 0, 1, 0x65, 3];
        assert_eq!(
            split_annexb(&stream),
            [&[0x67u8, 1][..], &[0x68, 2][..], &[0x65, 3][..]]
        );
    }
}
