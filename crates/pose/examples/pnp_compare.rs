//! Random non-planar PnP problems and our EPnP start for each, as JSON on stdout, for
//! bench/pnp_compare.py to solve again with OpenCV's `cv2.solvePnP(flags=SOLVEPNP_EPNP)`.
//!
//! ```sh
//! cargo run --release -p tagtrail-pose --example pnp_compare > bench/out/pnp.json
//! bench/.venv/bin/python bench/pnp_compare.py bench/out/pnp.json
//! ```
//! Image points are ideal normalised coordinates (a camera with f = 1000 px, so σ 1 px is
//! 1e-3); the truth and both solutions are rotation vectors and translations (metres).

use std::fmt::Write;

use tagtrail_geometry::Rng;
use tagtrail_geometry::nalgebra::{Point2, Point3, Vector3};
use tagtrail_geometry::pose::from_rvec_tvec;
use tagtrail_pose::epnp::epnp_pose;

fn list(v: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = v.into_iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(","))
}

fn main() {
    let mut rng = Rng::new(2027);
    let mut out = String::from("[\n");
    let mut first = true;
    for n in [4usize, 5, 6, 10, 50] {
        for sigma_px in [0.0, 1.0] {
            for _ in 0..200 {
                let (truth, obj) = loop {
                    let truth = from_rvec_tvec(
                        &Vector3::new(
                            rng.range(-1.5, 1.5),
                            rng.range(-1.5, 1.5),
                            rng.range(-3.0, 3.0),
                        ),
                        &Vector3::new(
                            rng.range(-0.5, 0.5),
                            rng.range(-0.5, 0.5),
                            rng.range(1.0, 4.0),
                        ),
                    );
                    let obj: Vec<Point3<f64>> = (0..n)
                        .map(|_| {
                            Point3::new(
                                rng.range(-0.4, 0.4),
                                rng.range(-0.3, 0.3),
                                rng.range(-0.3, 0.3),
                            )
                        })
                        .collect();
                    if obj.iter().all(|p| (truth * p).z > 0.2) {
                        break (truth, obj);
                    }
                };
                let img: Vec<Point2<f64>> = obj
                    .iter()
                    .map(|p| {
                        let c = truth * p;
                        let s = sigma_px / 1000.0;
                        Point2::new(c.x / c.z + s * rng.normal(), c.y / c.z + s * rng.normal())
                    })
                    .collect();
                let ours = epnp_pose(&obj, &img).ok();
                if !first {
                    out.push_str(",\n");
                }
                first = false;
                let rv =
                    |p: &tagtrail_geometry::Pose| list(p.rotation.scaled_axis().iter().copied());
                let tv = |p: &tagtrail_geometry::Pose| list(p.translation.vector.iter().copied());
                let _ = write!(
                    out,
                    "{{\"n\":{n},\"sigma_px\":{sigma_px},\"object\":{},\"image\":{},\"rvec\":{},\"tvec\":{},\"ours_rvec\":{},\"ours_tvec\":{}}}",
                    list(obj.iter().flat_map(|p| [p.x, p.y, p.z])),
                    list(img.iter().flat_map(|q| [q.x, q.y])),
                    rv(&truth),
                    tv(&truth),
                    ours.as_ref().map_or("null".into(), rv),
                    ours.as_ref().map_or("null".into(), tv),
                );
            }
        }
    }
    out.push_str("\n]\n");
    print!("{out}");
}
