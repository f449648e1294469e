//! From reflectance to the sensor's linear signal: ink and paper reflectances, exposure and the
//! illumination over the image (a linear gradient and radial vignetting).
//!
//! `signal(q) = 255 · exposure · illumination(q) · reflectance(q)` in 8-bit units (DN), with
//! `illumination(q) = max(0, 1 + gx·(u − uc)/w + gy·(v − vc)/h) · max(0, 1 − vignetting·ρ²)`,
//! `(uc, vc)` the image centre and `ρ` the distance from it divided by the half diagonal
//! (1 at the corners). With the defaults, paper is 229.5 DN and ink 20.4 DN.

use serde::{Deserialize, Serialize};

use crate::buffer::{FloatImage, each_row};
use crate::error::{RenderError, within};

/// Reflectances, exposure and lighting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Photometric {
    /// Reflectance of black ink, 0..1 (default 0.08, matte laser toner).
    #[serde(default = "default_ink")]
    pub ink: f64,
    /// Reflectance of white paper, 0..1 (default 0.9, office paper).
    #[serde(default = "default_paper")]
    pub paper: f64,
    /// Exposure × gain: the signal of a reflectance of 1 under unit light is `255·exposure`
    /// DN (default 1). Above 1/paper, paper saturates.
    #[serde(default = "default_exposure")]
    pub exposure: f64,
    /// Relative change of illumination across the image `[gx, gy]`: from the left edge to
    /// the right edge the light changes by `gx` (default `[0, 0]`).
    #[serde(default)]
    pub gradient: [f64; 2],
    /// Fraction of light lost at the image corners, falling off with the squared radius
    /// (default 0).
    #[serde(default)]
    pub vignetting: f64,
}

fn default_ink() -> f64 {
    0.08
}
fn default_paper() -> f64 {
    0.9
}
fn default_exposure() -> f64 {
    1.0
}

impl Default for Photometric {
    fn default() -> Self {
        Photometric {
            ink: default_ink(),
            paper: default_paper(),
            exposure: default_exposure(),
            gradient: [0.0, 0.0],
            vignetting: 0.0,
        }
    }
}

/// Largest exposure accepted: everything but pitch black saturates well before.
const MAX_EXPOSURE: f64 = 1000.0;

impl Photometric {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), RenderError> {
        within("photometric.ink", self.ink, 0.0, 1.0)?;
        within("photometric.paper", self.paper, 0.0, 1.0)?;
        within("photometric.exposure", self.exposure, 0.0, MAX_EXPOSURE)?;
        within("photometric.gradient[0]", self.gradient[0], -10.0, 10.0)?;
        within("photometric.gradient[1]", self.gradient[1], -10.0, 10.0)?;
        within("photometric.vignetting", self.vignetting, 0.0, 1.0)?;
        Ok(())
    }

    /// Turns a reflectance image into the linear signal, in DN.
    pub fn apply(&self, img: &mut FloatImage, parallel: bool) {
        let (w, h) = (img.width, img.height);
        let (uc, vc) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let half_diag2 = ((w * w + h * h) as f64 / 4.0).max(1e-12);
        let gain = 255.0 * self.exposure;
        let flat = self.gradient == [0.0, 0.0] && self.vignetting == 0.0;
        each_row(&mut img.data, w, parallel, |y, row| {
            let dv = y as f64 - vc;
            for (x, v) in row.iter_mut().enumerate() {
                let light = if flat {
                    1.0
                } else {
                    let du = x as f64 - uc;
                    let linear =
                        1.0 + self.gradient[0] * du / w as f64 + self.gradient[1] * dv / h as f64;
                    let radial = 1.0 - self.vignetting * (du * du + dv * dv) / half_diag2;
                    linear.max(0.0) * radial.max(0.0)
                };
                *v = (gain * light * *v as f64) as f32;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_lighting() {
        let p = Photometric::default();
        let mut img = FloatImage::filled(101, 51, p.paper as f32);
        p.apply(&mut img, false);
        assert!((img.get(0, 0) - 229.5).abs() < 1e-4);
        let lit = Photometric {
            gradient: [0.5, 0.0],
            vignetting: 0.2,
            ..p
        };
        let mut img = FloatImage::filled(101, 51, 1.0);
        lit.apply(&mut img, false);
        // Centre: unit light. Right edge (du = 50): 1 + 0.5·50/101, at ρ² = 50²/((101²+51²)/4).
        assert!((img.get(50, 25) - 255.0).abs() < 1e-3);
        let rho2 = 2500.0 / ((101.0f64 * 101.0 + 51.0 * 51.0) / 4.0);
        let want = 255.0 * (1.0 + 0.5 * 50.0 / 101.0) * (1.0 - 0.2 * rho2);
        assert!((img.get(100, 25) as f64 - want).abs() < 1e-3);
        assert!(Photometric { ink: 1.5, ..p }.validate().is_err());
        assert!(
            Photometric {
                exposure: f64::NAN,
                ..p
            }
            .validate()
            .is_err()
        );
    }
}
