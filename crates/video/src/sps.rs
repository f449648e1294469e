//! Just enough of the H.264 sequence parameter set (H.264 §7.3.2.1.1 and Annex E) to learn
//! whether luma is full range (0..255) or video range (16..235): phones record video range, and
//! decoded frames are stretched to full range so they match what OpenCV and ffmpeg deliver.

/// Reads bits MSB first from a NAL unit payload with emulation-prevention bytes removed.
struct Bits {
    data: Vec<u8>,
    pos: usize,
}

impl Bits {
    fn new(nal_payload: &[u8]) -> Self {
        // `00 00 03` protects start-code look-alikes; the 03 is not part of the payload.
        let mut data = Vec::with_capacity(nal_payload.len());
        let mut zeros = 0;
        for &b in nal_payload {
            if zeros >= 2 && b == 3 {
                zeros = 0;
                continue;
            }
            zeros = if b == 0 { zeros + 1 } else { 0 };
            data.push(b);
        }
        Bits { data, pos: 0 }
    }

    fn bit(&mut self) -> Option<u32> {
        let byte = *self.data.get(self.pos / 8)?;
        let bit = (byte >> (7 - self.pos % 8)) & 1;
        self.pos += 1;
        Some(bit as u32)
    }

    fn bits(&mut self, n: u32) -> Option<u32> {
        (0..n).try_fold(0u32, |acc, _| Some(acc << 1 | self.bit()?))
    }

    /// Unsigned Exp-Golomb code.
    fn ue(&mut self) -> Option<u32> {
        let mut zeros = 0;
        while self.bit()? == 0 {
            zeros += 1;
            if zeros > 31 {
                return None;
            }
        }
        Some(((1u64 << zeros) - 1 + self.bits(zeros)? as u64).min(u32::MAX as u64) as u32)
    }

    /// Signed Exp-Golomb code.
    fn se(&mut self) -> Option<i32> {
        let k = self.ue()? as i64;
        Some(if k % 2 == 1 { (k + 1) / 2 } else { -k / 2 } as i32)
    }
}

/// Whether the SPS (a whole NAL unit, header byte included) signals full-range samples.
/// `None` if the SPS cannot be parsed; absent VUI means video range, as the standard says.
pub(crate) fn full_range(sps_nal: &[u8]) -> Option<bool> {
    let mut b = Bits::new(sps_nal.get(1..)?);
    let profile = b.bits(8)?;
    b.bits(16)?; // constraint flags, level
    b.ue()?; // seq_parameter_set_id
    if matches!(
        profile,
        100 | 110 | 122 | 244 | 44 | 83 | 86 | 118 | 128 | 138 | 139 | 134 | 135
    ) {
        let chroma_format = b.ue()?;
        if chroma_format == 3 {
            b.bit()?; // separate_colour_plane_flag
        }
        b.ue()?; // bit_depth_luma_minus8
        b.ue()?; // bit_depth_chroma_minus8
        b.bit()?; // qpprime_y_zero_transform_bypass_flag
        if b.bit()? == 1 {
            let lists = if chroma_format == 3 { 12 } else { 8 };
            for i in 0..lists {
                if b.bit()? == 1 {
                    skip_scaling_list(&mut b, if i < 6 { 16 } else { 64 })?;
                }
            }
        }
    }
    b.ue()?; // log2_max_frame_num_minus4
    match b.ue()? {
        0 => {
            b.ue()?; // log2_max_pic_order_cnt_lsb_minus4
        }
        1 => {
            b.bit()?; // delta_pic_order_always_zero_flag
            b.se()?; // offset_for_non_ref_pic
            b.se()?; // offset_for_top_to_bottom_field
            let cycle = b.ue()?;
            if cycle > 255 {
                return None;
            }
            for _ in 0..cycle {
                b.se()?;
            }
        }
        _ => {}
    }
    b.ue()?; // max_num_ref_frames
    b.bit()?; // gaps_in_frame_num_value_allowed_flag
    b.ue()?; // pic_width_in_mbs_minus1
    b.ue()?; // pic_height_in_map_units_minus1
    if b.bit()? == 0 {
        b.bit()?; // mb_adaptive_frame_field_flag
    }
    b.bit()?; // direct_8x8_inference_flag
    if b.bit()? == 1 {
        for _ in 0..4 {
            b.ue()?; // frame_crop_{left,right,top,bottom}_offset
        }
    }
    if b.bit()? == 0 {
        return Some(false); // no VUI
    }
    if b.bit()? == 1 {
        // aspect_ratio_info_present_flag
        if b.bits(8)? == 255 {
            b.bits(32)?; // sar_width, sar_height
        }
    }
    if b.bit()? == 1 {
        b.bit()?; // overscan_appropriate_flag
    }
    if b.bit()? == 0 {
        return Some(false); // no video_signal_type
    }
    b.bits(3)?; // video_format
    Some(b.bit()? == 1)
}

fn skip_scaling_list(b: &mut Bits, size: usize) -> Option<()> {
    let (mut last, mut next) = (8i32, 8i32);
    for _ in 0..size {
        if next != 0 {
            next = (last + b.se()? + 256).rem_euclid(256);
        }
        if next != 0 {
            last = next;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_golomb() {
        // 1 | 010 | 011 | 00100 -> 0, 1, 2, 3
        let mut b = Bits::new(&[0b1010_0110, 0b0100_0000]);
        assert_eq!(b.ue(), Some(0));
        assert_eq!(b.ue(), Some(1));
        assert_eq!(b.ue(), Some(2));
        assert_eq!(b.ue(), Some(3));
        let mut b = Bits::new(&[0b0100_1100]);
        assert_eq!(b.se(), Some(1));
        assert_eq!(b.se(), Some(-1));
    }

    #[test]
    fn emulation_prevention_is_removed() {
        let b = Bits::new(&[0, 0, 3, 1, 0, 0, 3]);
        assert_eq!(b.data, [0, 0, 1, 0, 0]);
    }

    #[test]
    fn garbage_is_none_not_panic() {
        assert_eq!(full_range(&[]), None);
        assert_eq!(full_range(&[0x67]), None);
        assert_eq!(full_range(&[0x67, 100, 0, 0, 0]), None);
    }
}
