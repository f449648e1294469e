//! Temporal smoothing: a constant-velocity Kalman filter forward, a Rauch-Tung-Striebel pass
//! backward, on x, y and the (unwrapped) heading separately. Each measurement is weighted by
//! its own uncertainty; a long gap starts a new track.

use tagtrail_geometry::nalgebra::{Matrix2, Vector2};

use crate::config::SmoothConfig;
use crate::record::{FrameRecord, RobotEstimate, Status};
use crate::robot::wrap;

/// Smooths one coordinate: `(time, value, variance)` in, `(value, variance)` out, same order.
pub fn rts_1d(samples: &[(f64, f64, f64)], q: f64) -> Vec<(f64, f64)> {
    let n = samples.len();
    if n == 0 {
        return vec![];
    }
    let mut xf = Vec::with_capacity(n);
    let mut pf = Vec::with_capacity(n);
    let mut xp = Vec::with_capacity(n);
    let mut pp = Vec::with_capacity(n);
    let mut fs = Vec::with_capacity(n);
    let (t0, z0, r0) = samples[0];
    // Unknown velocity at the start: a wide prior.
    let mut x = Vector2::new(z0, 0.0);
    let mut p = Matrix2::new(r0, 0.0, 0.0, 1.0);
    let mut t_prev = t0;
    for (k, &(t, z, r)) in samples.iter().enumerate() {
        let dt = (t - t_prev).max(0.0);
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let qm = Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * q;
        let (x_pred, p_pred) = if k == 0 {
            (x, p)
        } else {
            (f * x, f * p * f.transpose() + qm)
        };
        let s = p_pred[(0, 0)] + r;
        let gain = Vector2::new(p_pred[(0, 0)], p_pred[(1, 0)]) / s;
        let innovation = z - x_pred[0];
        x = x_pred + gain * innovation;
        p = (Matrix2::identity() - gain * Vector2::new(1.0, 0.0).transpose()) * p_pred;
        p = (p + p.transpose()) / 2.0;
        xf.push(x);
        pf.push(p);
        xp.push(x_pred);
        pp.push(p_pred);
        fs.push(f);
        t_prev = t;
    }
    let mut xs = xf.clone();
    let mut ps = pf.clone();
    for k in (0..n - 1).rev() {
        let Some(inv) = pp[k + 1].try_inverse() else {
            continue;
        };
        let c = pf[k] * fs[k + 1].transpose() * inv;
        xs[k] = xf[k] + c * (xs[k + 1] - xp[k + 1]);
        ps[k] = pf[k] + c * (ps[k + 1] - pp[k + 1]) * c.transpose();
    }
    xs.iter()
        .zip(&ps)
        .map(|(x, p)| (x[0], p[(0, 0)].max(0.0)))
        .collect()
}

/// Fills `smoothed` for every record with an `ok` raw estimate.
pub fn smooth_records(records: &mut [FrameRecord], config: &SmoothConfig) {
    let idx: Vec<usize> = (0..records.len())
        .filter(|&i| records[i].status == Status::Ok && records[i].raw.is_some())
        .collect();
    let mut start = 0;
    while start < idx.len() {
        let mut end = start + 1;
        while end < idx.len()
            && records[idx[end]].time - records[idx[end - 1]].time <= config.max_gap_s
        {
            end += 1;
        }
        let track = &idx[start..end];
        let raw: Vec<RobotEstimate> = track
            .iter()
            .map(|&i| records[i].raw.expect("filtered"))
            .collect();
        let times: Vec<f64> = track.iter().map(|&i| records[i].time).collect();
        let pos_var = |e: &RobotEstimate| e.sigma_xy.max(config.min_position_sigma).powi(2);
        let head_var = |e: &RobotEstimate| e.sigma_heading.max(config.min_heading_sigma).powi(2);
        // Unwrap the heading so the filter never sees a jump of 2π.
        let mut unwrapped = Vec::with_capacity(raw.len());
        let mut prev = raw[0].heading;
        for e in &raw {
            let h = prev + wrap(e.heading - prev);
            unwrapped.push(h);
            prev = h;
        }
        let sx = rts_1d(
            &raw.iter()
                .zip(&times)
                .map(|(e, &t)| (t, e.x, pos_var(e)))
                .collect::<Vec<_>>(),
            config.position_q,
        );
        let sy = rts_1d(
            &raw.iter()
                .zip(&times)
                .map(|(e, &t)| (t, e.y, pos_var(e)))
                .collect::<Vec<_>>(),
            config.position_q,
        );
        let sh = rts_1d(
            &raw.iter()
                .zip(&times)
                .zip(&unwrapped)
                .map(|((e, &t), &h)| (t, h, head_var(e)))
                .collect::<Vec<_>>(),
            config.heading_q,
        );
        for (k, &i) in track.iter().enumerate() {
            records[i].smoothed = Some(RobotEstimate {
                x: sx[k].0,
                y: sy[k].0,
                heading: wrap(sh[k].0),
                sigma_xy: sx[k].1.max(sy[k].1).sqrt(),
                sigma_heading: sh[k].1.sqrt(),
            });
        }
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_a_noisy_ramp_beats_the_raw_samples() {
        let mut rng = tagtrail_geometry::Rng::new(7);
        let samples: Vec<(f64, f64, f64)> = (0..200)
            .map(|k| {
                let t = k as f64 / 25.0;
                (t, 0.1 * t + rng.range(-0.002, 0.002), 0.001f64.powi(2))
            })
            .collect();
        let out = rts_1d(&samples, 0.01);
        let raw_err: f64 = samples
            .iter()
            .map(|(t, z, _)| (z - 0.1 * t).abs())
            .sum::<f64>()
            / 200.0;
        let err: f64 = samples
            .iter()
            .zip(&out)
            .map(|((t, _, _), (x, _))| (x - 0.1 * t).abs())
            .sum::<f64>()
            / 200.0;
        assert!(err < raw_err / 2.0, "smoothed {err} raw {raw_err}");
        assert!(out.iter().all(|(_, v)| *v > 0.0 && *v < 0.001f64.powi(2)));
    }
}
