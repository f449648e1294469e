//! The rich per-frame CSV: every frame with its status, raw and smoothed estimates (cm, deg,
//! as the e-Yantra files) and uncertainty. Text only; the caller writes it.

use std::fmt::Write;

use crate::{RobotEstimate, Trace};

/// Header of [`rich_csv`].
pub const RICH_CSV_HEADER: &str = "frame,time_s,status,x_cm,y_cm,heading_deg,sigma_xy_cm,sigma_heading_deg,smoothed_x_cm,smoothed_y_cm,smoothed_heading_deg,arena_detected,arena_used,arena_rms_px,robot_rms_px,period";

fn push_estimate(s: &mut String, e: Option<RobotEstimate>, with_sigma: bool) {
    match e {
        Some(e) => {
            let _ = write!(
                s,
                ",{:.4},{:.4},{:.3}",
                e.x * 100.0,
                e.y * 100.0,
                e.heading.to_degrees()
            );
            if with_sigma {
                let _ = write!(
                    s,
                    ",{:.4},{:.3}",
                    e.sigma_xy * 100.0,
                    e.sigma_heading.to_degrees()
                );
            }
        }
        None => s.push_str(if with_sigma { ",,,,," } else { ",,," }),
    }
}

fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or(String::new(), |x| format!("{x:.4}"))
}

/// One line per frame (empty fields where a value is unknown).
pub fn rich_csv(trace: &Trace) -> String {
    let mut s = String::with_capacity(128 * (trace.records.len() + 1));
    s.push_str(RICH_CSV_HEADER);
    s.push('\n');
    for r in &trace.records {
        let _ = write!(s, "{},{:.6},{}", r.frame, r.time, r.status.as_str());
        push_estimate(&mut s, r.raw, true);
        push_estimate(&mut s, r.smoothed, false);
        let _ = writeln!(
            s,
            ",{},{},{},{},{}",
            r.arena_detected,
            r.arena_used,
            opt(r.arena_rms_px),
            opt(r.robot_rms_px),
            r.period.map_or(String::new(), |p| p.to_string())
        );
    }
    s
}
