//! The whole calibration: check the views, start (Zhang, then each view's pose by PnP),
//! refuse degenerate view sets, solve, reject outliers and re-solve, then measure.

use nalgebra::{Point2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use tagtrail_geometry::{CameraModel, Pose};

use crate::CalibError;
use crate::covariance::{ParameterSigma, parameter_sigmas, residual_variance};
use crate::coverage::{Coverage, POOR_COVERAGE, coverage};
use crate::model::{IntrinsicLayout, ModelFlags};
use crate::observation::View;
use crate::residuals::residuals;
use crate::robust::{RejectConfig, threshold};
use crate::solve::{SolveConfig, solve};
use crate::zhang::initial_cameras;

/// A solved start: its cost, camera, per-view poses, dropped views and iterations.
type Start = (f64, CameraModel, Vec<Pose>, Vec<Option<String>>, usize);

/// Everything a calibration can be told.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibConfig {
    /// Model and fixed parameters.
    #[serde(default)]
    pub flags: ModelFlags,
    /// Fewest views accepted (default 3: Zhang's start needs two planes in general position,
    /// and one more makes the result checkable).
    pub min_views: usize,
    /// Views with fewer points are dropped with a warning (default 6).
    pub min_points_per_view: usize,
    /// Views whose board normals all lie within this angle of each other are degenerate
    /// (parallel planes do not determine the focal length), degrees (default 3).
    pub min_view_spread_deg: f64,
    /// A focal length whose relative standard deviation exceeds this is refused as not
    /// determined (default 0.05).
    pub max_relative_focal_sigma: f64,
    /// Outlier rule.
    pub reject: RejectConfig,
    /// Solver stopping rules.
    pub solve: SolveConfig,
    /// Coverage grid `[cols, rows]` (default 8x6).
    pub coverage_grid: [usize; 2],
}

impl Default for CalibConfig {
    fn default() -> Self {
        CalibConfig {
            flags: ModelFlags::default(),
            min_views: 3,
            min_points_per_view: 6,
            min_view_spread_deg: 3.0,
            max_relative_focal_sigma: 0.05,
            reject: RejectConfig::default(),
            solve: SolveConfig::default(),
            coverage_grid: [8, 6],
        }
    }
}

/// One view in the result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewResult {
    /// The observations, as given.
    pub view: View,
    /// `T_camera_target` (the identity for a view rejected before any solve).
    pub t_camera_target: Pose,
    /// Residual of each point, pixels (`None`: does not project).
    pub residuals: Vec<Option<Vector2<f64>>>,
    /// Whether each point took part in the final solve.
    pub active: Vec<bool>,
    /// RMS over the active points, pixels.
    pub rms: f64,
    /// Why the view was left out, if it was.
    pub rejected: Option<String>,
}

/// The calibrated camera, how well it fits and what it was made from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The camera.
    pub camera: CameraModel,
    /// Flags it was solved with.
    pub flags: ModelFlags,
    /// Every view given, used or not.
    pub views: Vec<ViewResult>,
    /// RMS reprojection error over all active points (OpenCV's definition: per point), px.
    pub rms: f64,
    /// The largest active residual: `(view index, point index, length px)`.
    pub worst: (usize, usize, f64),
    /// Values and standard deviations of the parameters.
    pub sigmas: Vec<ParameterSigma>,
    /// Residual standard deviation per coordinate, px.
    pub residual_sigma: f64,
    /// Active points / rejected corners (in used views).
    pub points_used: usize,
    /// Corners rejected as outliers in views that were kept.
    pub corners_rejected: usize,
    /// Image coverage of the active points.
    pub coverage: Coverage,
    /// Solver iterations over all rounds.
    pub iterations: usize,
    /// Things the user should know (poor coverage, dropped views, …).
    pub warnings: Vec<String>,
}

impl Calibration {
    /// Indices of the views used.
    pub fn used_views(&self) -> impl Iterator<Item = usize> + '_ {
        self.views
            .iter()
            .enumerate()
            .filter(|(_, v)| v.rejected.is_none())
            .map(|(i, _)| i)
    }
}

fn check_views(
    views: &[View],
    config: &CalibConfig,
) -> Result<(u32, u32, Vec<Option<String>>), CalibError> {
    let first = views.first().ok_or(CalibError::TooFewViews {
        needed: config.min_views,
        got: 0,
        detail: String::new(),
    })?;
    let mut dropped = vec![None; views.len()];
    for (k, v) in views.iter().enumerate() {
        if (v.width, v.height) != (first.width, first.height) {
            return Err(CalibError::MixedResolution {
                view: v.name.clone(),
                width: v.width,
                height: v.height,
                first: first.name.clone(),
                first_width: first.width,
                first_height: first.height,
            });
        }
        for c in &v.points {
            if !(c.object.iter().all(|x| x.is_finite()) && c.image.iter().all(|x| x.is_finite())) {
                return Err(CalibError::BadView {
                    view: v.name.clone(),
                    reason: format!("point {} is not finite", c.id),
                });
            }
            if c.object.z.abs() > 1e-9 {
                return Err(CalibError::BadView {
                    view: v.name.clone(),
                    reason: format!(
                        "object point {} has z = {} (targets must be planar, z = 0)",
                        c.id, c.object.z
                    ),
                });
            }
        }
        if v.points.len() < config.min_points_per_view {
            dropped[k] = Some(format!(
                "only {} points (at least {} needed)",
                v.points.len(),
                config.min_points_per_view
            ));
        }
    }
    Ok((first.width, first.height, dropped))
}

fn rms_of(res: &[Option<Vector2<f64>>], active: &[bool]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (r, &a) in res.iter().zip(active) {
        if a && let Some(r) = r {
            s += r.norm_squared();
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// Calibrates a camera from views of planar targets.
pub fn calibrate(views: Vec<View>, config: &CalibConfig) -> Result<Calibration, CalibError> {
    if config.min_views < 1 {
        return Err(CalibError::InvalidConfig {
            field: "min_views",
            expected: "at least 1",
            value: "0".into(),
        });
    }
    if !(config.flags.aspect_ratio.is_finite() && config.flags.aspect_ratio > 0.0) {
        return Err(CalibError::InvalidConfig {
            field: "aspect_ratio",
            expected: "finite and > 0",
            value: config.flags.aspect_ratio.to_string(),
        });
    }
    let (width, height, mut dropped) = check_views(&views, config)?;
    let layout = IntrinsicLayout::new(config.flags);
    let mut warnings = vec![];
    let need = |dropped: &[Option<String>]| -> Result<Vec<usize>, CalibError> {
        let used: Vec<usize> = (0..views.len()).filter(|&k| dropped[k].is_none()).collect();
        if used.len() < config.min_views {
            let detail: Vec<String> = dropped
                .iter()
                .zip(&views)
                .filter_map(|(d, v)| d.as_ref().map(|d| format!("{}: {d}", v.name)))
                .collect();
            return Err(CalibError::TooFewViews {
                needed: config.min_views,
                got: used.len(),
                detail: if detail.is_empty() {
                    String::new()
                } else {
                    format!("; dropped {}", detail.join(", "))
                },
            });
        }
        Ok(used)
    };
    let used = need(&dropped)?;
    let used_views: Vec<View> = used.iter().map(|&k| views[k].clone()).collect();
    let starts = initial_cameras(&used_views, width, height, &layout)?;
    let all_active: Vec<Vec<bool>> = views.iter().map(|v| vec![true; v.points.len()]).collect();
    // Solve from each start (each view's starting pose by PnP from that camera); keep the
    // lowest cost.
    let mut best: Option<Start> = None;
    let mut last_err = None;
    for camera0 in starts {
        let mut poses = vec![Pose::identity(); views.len()];
        let mut dropped_here = dropped.clone();
        for &k in &used {
            let v = &views[k];
            let obj: Vec<_> = v.points.iter().map(|c| c.object).collect();
            let img: Vec<_> = v.points.iter().map(|c| c.image).collect();
            match tagtrail_pose::solve_pnp(&camera0, &obj, &img) {
                Ok(s) => poses[k] = s.t_camera_object,
                Err(e) => dropped_here[k] = Some(format!("no starting pose ({e})")),
            }
        }
        let used_here = match need(&dropped_here) {
            Ok(u) => u,
            Err(e) => {
                last_err = Some(e);
                continue;
            }
        };
        check_spread(
            &used_here.iter().map(|&k| poses[k]).collect::<Vec<_>>(),
            config,
        )?;
        let vs: Vec<View> = used_here.iter().map(|&k| views[k].clone()).collect();
        let act: Vec<Vec<bool>> = used_here.iter().map(|&k| all_active[k].clone()).collect();
        let ps: Vec<Pose> = used_here.iter().map(|&k| poses[k]).collect();
        match solve(&layout, &vs, &act, &camera0, &ps, &config.solve) {
            Ok(sol) => {
                for (i, &k) in used_here.iter().enumerate() {
                    poses[k] = sol.poses[i];
                }
                if best.as_ref().is_none_or(|b| sol.cost < b.0) {
                    best = Some((sol.cost, sol.camera, poses, dropped_here, sol.iterations));
                }
            }
            Err(e) => last_err = Some(e),
        }
    }
    let Some((_, camera_start, mut poses, dropped_start, start_iterations)) = best else {
        return Err(last_err.unwrap_or(CalibError::Failed {
            reason: "no start converged".into(),
        }));
    };
    dropped = dropped_start;
    let used = need(&dropped)?;

    let mut active: Vec<Vec<bool>> = views.iter().map(|v| vec![true; v.points.len()]).collect();
    let mut camera = camera_start;
    let mut iterations = start_iterations;
    let mut used = used;
    let mut round = 0;
    let solution = loop {
        let vs: Vec<View> = used.iter().map(|&k| views[k].clone()).collect();
        let act: Vec<Vec<bool>> = used.iter().map(|&k| active[k].clone()).collect();
        let ps: Vec<Pose> = used.iter().map(|&k| poses[k]).collect();
        let sol = solve(&layout, &vs, &act, &camera, &ps, &config.solve)?;
        iterations += sol.iterations;
        camera = sol.camera;
        for (i, &k) in used.iter().enumerate() {
            poses[k] = sol.poses[i];
        }
        round += 1;
        if !config.reject.enabled || round > config.reject.max_rounds {
            break sol;
        }
        let res = residuals(&camera, &sol.poses, &vs);
        let norms: Vec<f64> = res
            .iter()
            .zip(&act)
            .flat_map(|(r, a)| {
                r.iter()
                    .zip(a)
                    .filter(|(_, a)| **a)
                    .map(|(r, _)| r.map_or(f64::INFINITY, |r| r.norm()))
            })
            .collect();
        let t = threshold(&norms, &config.reject);
        let mut changed = false;
        for (i, &k) in used.iter().enumerate() {
            let mut outliers = 0;
            for (p, r) in res[i].iter().enumerate() {
                let bad = r.is_none_or(|r| r.norm() > t);
                if bad {
                    outliers += 1;
                    if active[k][p] {
                        active[k][p] = false;
                        changed = true;
                    }
                }
            }
            let share = outliers as f64 / res[i].len().max(1) as f64;
            let left = active[k].iter().filter(|&&a| a).count();
            if share > config.reject.max_view_outlier_share {
                dropped[k] = Some(format!(
                    "{outliers} of {} corners are outliers (> {t:.2} px)",
                    res[i].len()
                ));
                changed = true;
            } else if left < config.min_points_per_view {
                dropped[k] = Some(format!("only {left} corners left after outlier rejection"));
                changed = true;
            }
        }
        if !changed {
            break sol;
        }
        used = need(&dropped)?;
    };

    let rel = parameter_sigmas(&solution, &layout);
    let fsig = rel
        .iter()
        .find(|p| p.name == "fy")
        .map(|p| p.sigma / p.value)
        .unwrap_or(0.0);
    if !fsig.is_finite() || fsig > config.max_relative_focal_sigma {
        return Err(CalibError::Degenerate {
            reason: format!(
                "the focal length is not determined by these views (relative σ {:.1}%); tilt the board in different directions",
                fsig * 100.0
            ),
        });
    }
    if !solution.converged {
        warnings.push(format!(
            "the solver stopped at its iteration limit ({}) before converging",
            config.solve.max_iterations
        ));
    }

    // Final residuals of every view under the final camera (also of rejected ones, for audit).
    let all_res = residuals(&camera, &poses, &views);
    let mut results = Vec::with_capacity(views.len());
    let (mut sum, mut n, mut worst, mut rejected_corners) = (0.0, 0usize, (0, 0, 0.0f64), 0);
    for (k, v) in views.iter().enumerate() {
        let used_here = dropped[k].is_none();
        let act: Vec<bool> = if used_here {
            active[k].clone()
        } else {
            vec![false; v.points.len()]
        };
        if used_here {
            rejected_corners += act.iter().filter(|&&a| !a).count();
            for (p, (r, &a)) in all_res[k].iter().zip(&act).enumerate() {
                if a && let Some(r) = r {
                    let e = r.norm();
                    sum += e * e;
                    n += 1;
                    if e > worst.2 {
                        worst = (k, p, e);
                    }
                }
            }
        }
        results.push(ViewResult {
            view: v.clone(),
            t_camera_target: poses[k],
            rms: rms_of(&all_res[k], if used_here { &act } else { &active[k] }),
            residuals: all_res[k].clone(),
            active: act,
            rejected: dropped[k].clone(),
        });
    }
    for r in &results {
        if let Some(why) = &r.rejected {
            warnings.push(format!("view `{}` not used: {why}", r.view.name));
        }
    }
    if rejected_corners > 0 {
        warnings.push(format!("{rejected_corners} corners rejected as outliers"));
    }
    let acts: Vec<Vec<bool>> = results.iter().map(|r| r.active.clone()).collect();
    let cov = coverage(
        &views,
        &acts,
        width,
        height,
        config.coverage_grid[0],
        config.coverage_grid[1],
    );
    if cov.fraction < POOR_COVERAGE || !cov.corners_covered {
        warnings.push(format!(
            "poor coverage: corners in {:.0}% of the image's {}x{} cells{}; distortion is extrapolated where there are none",
            cov.fraction * 100.0,
            cov.cols,
            cov.rows,
            if cov.corners_covered { "" } else { ", none in an image corner" }
        ));
    }
    if !invertible_over_image(&camera) {
        warnings.push("the fitted distortion folds over inside the image: it cannot be undistorted everywhere (too few views near the edges?)".into());
    }
    Ok(Calibration {
        camera,
        flags: config.flags,
        rms: if n == 0 { 0.0 } else { (sum / n as f64).sqrt() },
        worst,
        residual_sigma: residual_variance(&solution, &layout)
            .unwrap_or(f64::NAN)
            .sqrt(),
        sigmas: rel,
        points_used: n,
        corners_rejected: rejected_corners,
        coverage: cov,
        iterations,
        warnings,
        views: results,
    })
}

/// Refuses view sets whose boards are all (nearly) parallel.
fn check_spread(poses: &[Pose], config: &CalibConfig) -> Result<(), CalibError> {
    let normals: Vec<Vector3<f64>> = poses.iter().map(|p| p.rotation * Vector3::z()).collect();
    let mut spread: f64 = 0.0;
    for a in &normals {
        for b in &normals {
            spread = spread.max(a.dot(b).clamp(-1.0, 1.0).acos());
        }
    }
    if spread.to_degrees() < config.min_view_spread_deg {
        return Err(CalibError::Degenerate {
            reason: format!(
                "all boards are parallel to each other (largest angle between them {:.2}°, at least {}° needed): the focal length cannot be told from the distance",
                spread.to_degrees(),
                config.min_view_spread_deg
            ),
        });
    }
    Ok(())
}

/// True when every pixel on the image border undistorts (the model does not fold inside).
fn invertible_over_image(camera: &CameraModel) -> bool {
    let (w, h) = (camera.width as f64 - 0.5, camera.height as f64 - 0.5);
    let steps = 16;
    (0..=steps).all(|i| {
        let t = i as f64 / steps as f64;
        [
            Point2::new(-0.5 + t * (w + 0.5), -0.5),
            Point2::new(-0.5 + t * (w + 0.5), h),
            Point2::new(-0.5, -0.5 + t * (h + 0.5)),
            Point2::new(w, -0.5 + t * (h + 0.5)),
        ]
        .iter()
        .all(|q| camera.unproject(q).is_some())
    })
}
