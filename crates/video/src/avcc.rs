//! The `avcC` box (AVCDecoderConfigurationRecord, ISO/IEC 14496-15 §5.3.3): the H.264 parameter
//! sets (SPS, PPS) and the byte length of the NAL size prefixes used by the samples.

use crate::bmff::Reader;

/// The parts of an `avcC` record a decoder needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct AvcConfig {
    /// Bytes in each sample's NAL length prefix: 1, 2 or 4.
    pub(crate) length_size: usize,
    /// Sequence parameter sets, without start codes.
    pub(crate) sps: Vec<Vec<u8>>,
    /// Picture parameter sets, without start codes.
    pub(crate) pps: Vec<Vec<u8>>,
}

impl AvcConfig {
    /// Parses the payload of an `avcC` box.
    pub(crate) fn parse(payload: &[u8]) -> Result<Self, String> {
        let mut r = Reader::new(payload, "avcC");
        let version = r.u8()?;
        if version != 1 {
            return Err(format!(
                "avcC configuration version is {version}, expected 1"
            ));
        }
        r.skip(3)?; // profile, compatibility, level: the SPS itself carries them
        let length_size = (r.u8()? & 0b11) as usize + 1;
        if length_size == 3 {
            return Err("avcC declares 3-byte NAL lengths, which H.264 does not allow".into());
        }
        let sps_count = (r.u8()? & 0b1_1111) as usize;
        let mut sps = Vec::with_capacity(sps_count);
        for _ in 0..sps_count {
            let n = r.u16()? as usize;
            sps.push(r.bytes(n)?.to_vec());
        }
        let pps_count = r.u8()? as usize;
        let mut pps = Vec::with_capacity(pps_count);
        for _ in 0..pps_count {
            let n = r.u16()? as usize;
            pps.push(r.bytes(n)?.to_vec());
        }
        // High-profile records may carry chroma format and bit depth after this; the SPS has
        // the same fields, so they are not read.
        Ok(AvcConfig {
            length_size,
            sps,
            pps,
        })
    }

    /// Builds the `avcC` payload for one SPS and one PPS with 4-byte NAL lengths.
    pub(crate) fn to_bytes(sps: &[u8], pps: &[u8]) -> Result<Vec<u8>, String> {
        if sps.len() < 4 {
            return Err(format!("the encoder's SPS is only {} bytes", sps.len()));
        }
        let sps_len = u16::try_from(sps.len()).map_err(|_| "SPS longer than 65535 bytes")?;
        let pps_len = u16::try_from(pps.len()).map_err(|_| "PPS longer than 65535 bytes")?;
        let profile = sps[1];
        let mut out = vec![
            1,        // configurationVersion
            profile,  // AVCProfileIndication
            sps[2],   // profile_compatibility (constraint flags)
            sps[3],   // AVCLevelIndication
            0xfc | 3, // reserved 6 bits + lengthSizeMinusOne = 3
            0xe0 | 1, // reserved 3 bits + one SPS
        ];
        out.extend_from_slice(&sps_len.to_be_bytes());
        out.extend_from_slice(sps);
        out.push(1);
        out.extend_from_slice(&pps_len.to_be_bytes());
        out.extend_from_slice(pps);
        // 14496-15 requires these four bytes for the High profiles. OpenH264 writes 4:2:0
        // 8-bit only, so the values are fixed.
        if matches!(profile, 100 | 110 | 122 | 144) {
            out.extend_from_slice(&[0xfc | 1, 0xf8, 0xf8, 0]);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let sps = [0x67, 66, 0xc0, 30, 0xaa];
        let pps = [0x68, 0xce, 0x3c, 0x80];
        let bytes = AvcConfig::to_bytes(&sps, &pps).unwrap();
        let cfg = AvcConfig::parse(&bytes).unwrap();
        assert_eq!(cfg.length_size, 4);
        assert_eq!(cfg.sps, vec![sps.to_vec()]);
        assert_eq!(cfg.pps, vec![pps.to_vec()]);
        assert!(AvcConfig::parse(&bytes[..bytes.len() - 1]).is_err());
    }
}
