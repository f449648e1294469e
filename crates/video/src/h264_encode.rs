//! Gray images to H.264 access units with OpenH264: sets the encoder up, feeds it the image as
//! the luma plane with flat chroma, and turns its Annex B output into one AVCC-framed MP4
//! sample, keeping the parameter sets apart for the `avcC` box.

use openh264::OpenH264API;
use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode,
    UsageType, VuiConfig,
};
use openh264::formats::YUVSource;
use tagtrail_image::GrayImage;

use crate::annexb::{NAL_IDR, NAL_PPS, NAL_SPS, nal_type, push_avcc, split_annexb};

/// Encoder settings after defaults are resolved.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EncodeSettings {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) fps: f64,
    pub(crate) bitrate_bps: u32,
    pub(crate) keyframe_interval: u32,
    pub(crate) threads: u16,
}

/// An OpenH264 encoder for gray frames of one size.
pub(crate) struct H264Encoder {
    encoder: Encoder,
    width: usize,
    height: usize,
    /// Flat chroma (128 = no colour) for both U and V, allocated once.
    chroma: Vec<u8>,
    sps: Option<Vec<u8>>,
    pps: Option<Vec<u8>>,
}

impl H264Encoder {
    pub(crate) fn new(s: EncodeSettings) -> Result<Self, String> {
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps(s.bitrate_bps))
            .max_frame_rate(FrameRate::from_hz(s.fps as f32))
            .rate_control_mode(RateControlMode::Bitrate)
            // A skipped frame would leave a hole in the timeline; quality drops instead.
            .skip_frames(false)
            .usage_type(UsageType::CameraVideoRealTime)
            .intra_frame_period(IntraFramePeriod::from_num_frames(s.keyframe_interval))
            .num_threads(s.threads.max(1))
            // Full range: gray 0..255 is stored as is, and decoders are told so.
            .vui(VuiConfig::bt709().full_range(true));
        let mut encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| format!("cannot create the OpenH264 encoder: {e}"))?;
        silence_log(&mut encoder);
        Ok(H264Encoder {
            encoder,
            width: s.width,
            height: s.height,
            chroma: vec![128; (s.width / 2) * (s.height / 2)],
            sps: None,
            pps: None,
        })
    }

    /// Encodes one image (of the encoder's size) into `sample` as AVCC-framed NAL units.
    /// Returns whether it is an IDR picture. An empty `sample` means the encoder dropped it.
    pub(crate) fn encode(
        &mut self,
        image: &GrayImage,
        sample: &mut Vec<u8>,
    ) -> Result<bool, String> {
        let source = GrayYuv {
            y: image.as_bytes(),
            chroma: &self.chroma,
            width: self.width,
            height: self.height,
        };
        let (stream, frame_type) = match self.encoder.encode(&source) {
            Ok(bits) => (bits.to_vec(), bits.frame_type()),
            Err(e) => return Err(e.to_string()),
        };
        sample.clear();
        let mut idr = frame_type == FrameType::IDR;
        for nal in split_annexb(&stream) {
            match nal_type(nal) {
                // Parameter sets go to avcC once; OpenH264 repeats them before every IDR.
                NAL_SPS => remember(&mut self.sps, nal, "SPS")?,
                NAL_PPS => remember(&mut self.pps, nal, "PPS")?,
                t => {
                    idr |= t == NAL_IDR;
                    push_avcc(nal, sample)?;
                }
            }
        }
        Ok(idr)
    }

    /// The SPS and PPS, once the first frame is encoded.
    pub(crate) fn parameter_sets(&self) -> Option<(&[u8], &[u8])> {
        Some((self.sps.as_deref()?, self.pps.as_deref()?))
    }
}

/// Keeps the first parameter set; a different one later would need a second sample entry,
/// which OpenH264 with constant parameter-set ids never produces.
fn remember(slot: &mut Option<Vec<u8>>, nal: &[u8], what: &str) -> Result<(), String> {
    match slot {
        None => {
            *slot = Some(nal.to_vec());
            Ok(())
        }
        Some(first) if first.as_slice() == nal => Ok(()),
        Some(_) => Err(format!("the encoder changed its {what} mid-stream")),
    }
}

/// Turns OpenH264's own log off before the encoder initialises on the first frame. Otherwise
/// every writer prints a warning that bitrate cannot be controlled without frame skipping; it
/// is controlled (files come out within 1% of the target) and errors reach us as error codes.
fn silence_log(encoder: &mut Encoder) {
    let mut level = openh264_sys2::WELS_LOG_QUIET;
    // SAFETY: TRACE_LEVEL reads one 32-bit integer through the pointer, which points to a live
    // local, and OpenH264 accepts this option before initialisation (SetOption in
    // welsEncoderExt.cpp exempts it from the initialised check). The call changes no
    // encoding parameter, which is all `raw_api` asks of its users.
    unsafe {
        encoder.raw_api().set_option(
            openh264_sys2::ENCODER_OPTION_TRACE_LEVEL,
            (&raw mut level).cast(),
        );
    }
}

/// A gray image as I420 for the encoder: the image is the luma plane, chroma is flat 128.
struct GrayYuv<'a> {
    y: &'a [u8],
    chroma: &'a [u8],
    width: usize,
    height: usize,
}

impl YUVSource for GrayYuv<'_> {
    fn dimensions(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn strides(&self) -> (usize, usize, usize) {
        (self.width, self.width / 2, self.width / 2)
    }

    fn y(&self) -> &[u8] {
        self.y
    }

    fn u(&self) -> &[u8] {
        self.chroma
    }

    fn v(&self) -> &[u8] {
        self.chroma
    }
}
