"""Video → robot trace, tagtrail against a pipeline built from OpenCV alone, on the same
rendered H.264 videos with exact truth.

OpenCV pipeline (the original e-Yantra tool's method plus undistortion): ArucoDetector
(CORNER_REFINE_SUBPIX) on the arena markers of a calibration pan → calibrateCamera; per frame of
the tripod video: solvePnP (ITERATIVE) on every detected arena corner, the robot marker's corners
undistorted (undistortPoints) and their rays intersected with the plane z = marker height; centre
= mean of the four points, heading = direction of the marker's top edge.
tagtrail: `tagtrail calibrate arena` on the same pan, then `tagtrail localize` (per frame, and
with --fixed-camera).

Usage: localize.py TAGTRAIL OUT_DIR [--quick]   (run through bench/localize.sh)
"""
import json
import math
import os
import resource
import subprocess
import sys
import time
import tomllib

import cv2
import numpy as np

SHARED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "data", "eyantra-2012-arena")
HFOV = math.radians(65.0)
W, H = 1920, 1080
FX = (W / 2) / math.tan(HFOV / 2)
CAMERA = {"width": W, "height": H, "fx": FX, "fy": FX * 1.0008, "cx": 961.3, "cy": 538.2,
          "distortion": {"model": "brown_conrady", "k1": 0.09, "k2": -0.21, "p1": 0.0004, "p2": -0.0003, "k3": 0.09}}


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, **kw)


def chain(track, count):
    """Branch indices that drive on from one another, from the start node."""
    paths = track["path"]
    node = track.get("start", paths[0]["from"])
    out = []
    while len(out) < count:
        nxt = [i for i, p in enumerate(paths) if p["from"] == node and i not in out]
        if not nxt:
            break
        out.append(nxt[0])
        node = paths[nxt[0]]["to"]
    return out


def scenes(out, quick):
    """Sequence JSON files: (name, pan, tripod, layout for localize, variant)."""
    frames = 40 if quick else 100
    ey_layout_path = os.path.join(out, "eyantra_track.toml")
    have_eyantra = os.path.exists(os.path.join(SHARED, "arena_artwork.png"))
    result = []
    for arena in ["builtin"] + (["eyantra"] if have_eyantra else []):
        if arena == "builtin":
            floor = [{"name": "floor", "t_world_plane": {"rvec": [0, 0, 0], "tvec": [0, 0, 0]},
                      "texture": {"kind": "layout", "layout": "builtin"}}]
            tripod_planes = floor
            layout_arg = "builtin"
            branches = [0, 1, 2, 4]
            robot = None
            eye, target = [0.95, -0.75, 1.55], [0.9, 0.8, 0.0]
            pan_target, pan_distance = [0.9144, 0.9144, 0.0], [1.6, 2.6]
            # A "hand" 8 cm above the floor over the right edge's markers.
            occluder = ([1.55, 0.45, 0.08], [0.35, 0.9])
        else:
            run([TAGTRAIL, "arena", "import-ideal", os.path.join(SHARED, "Ideal_File.txt"), "--scale", "1.0048",
                 "--offset-cm", "1.69,2.75", "-o", ey_layout_path], stderr=subprocess.DEVNULL)
            layout = tomllib.load(open(ey_layout_path, "rb"))
            art = {"name": "artwork", "t_world_plane": {"rvec": [0, 0, 0], "tvec": [0, 0, 0]},
                   "texture": {"kind": "image", "source": os.path.abspath(os.path.join(SHARED, "arena_artwork.png")),
                               "size": [1.8288, 1.8288], "markers": "eyantra2012"}}
            floor = [art]
            # The track drives the robot but must not be seen: its layout plane lies 1 mm under the
            # artwork, and the robot marker is raised by the same 1 mm (truth: marker 10.5 cm up).
            hidden = {"name": "track", "t_world_plane": {"rvec": [0, 0, 0], "tvec": [0, 0, -0.001]},
                      "texture": {"kind": "layout", "layout": layout}}
            tripod_planes = [art, hidden]
            layout_arg = ey_layout_path
            branches = chain(layout["track"], 6)
            robot = dict(layout["robot"])
            robot["height"] = robot["height"] + 0.001
            eye, target = [0.9144, -0.9, 1.8], [0.9144, 0.85, 0.0]
            pan_target, pan_distance = [0.9144, 0.35, 0.0], [1.1, 1.9]
            # A "hand" 8 cm above the floor over a third of the strip.
            occluder = ([1.1, 0.0, 0.08], [0.5, 0.25])
        # (name, noise σ, motion blur px, photometric, occluder plane)
        dim = {"exposure": 0.45, "gradient": [0.5, 0.3], "vignetting": 0.35}
        hand = {"name": "hand", "t_world_plane": {"rvec": [0, 0, 0], "tvec": occluder[0]},
                "texture": {"kind": "solid", "size": occluder[1], "level": 0.35}}
        variants = [("clean", 1.5, 0.8, None, None)] + ([] if quick else [
            ("noisy+blurred", 4.0, 2.5, None, None),
            ("dim, uneven light", 1.5, 0.8, dim, None),
            ("strip partly covered", 1.5, 0.8, None, hand),
        ])
        pan = {"fps": 10, "frames": 40,
               "scene": {"seed": 2, "t_world_camera": {"eye": [0.9, -1.0, 1.5], "target": [0.9, 0.9, 0.0]},
                         "camera": CAMERA, "degradations": {"noise_sigma": 1.5, "motion_length": 0.8}, "plane": floor},
               "motion": {"kind": "sweep", "target": pan_target, "distance": pan_distance, "elevation": [0.75, 1.3],
                          "turns": 0.6, "seed": 11}}
        pan_path = os.path.join(out, f"{arena}_pan.json")
        json.dump(pan, open(pan_path, "w"))
        for name, noise, blur, light, occluder_plane in variants:
            motion = {"kind": "tripod", "branches": branches, "speed": 0.25, "start": 0.05, "layout_plane": len(tripod_planes) - 1}
            if robot:
                motion["robot"] = robot
            planes = tripod_planes + ([occluder_plane] if occluder_plane else [])
            scene = {"seed": 7, "t_world_camera": {"eye": eye, "target": target}, "camera": CAMERA,
                     "degradations": {"noise_sigma": noise, "motion_length": blur}, "plane": planes}
            if light:
                scene["photometric"] = light
            tripod = {"fps": 25, "frames": frames, "scene": scene, "motion": motion}
            slug = name.split(",")[0].split(" ")[0].replace("+", "_")
            tri_path = os.path.join(out, f"{arena}_{slug}_tripod.json")
            json.dump(tripod, open(tri_path, "w"))
            result.append((arena, name, pan_path, tri_path, layout_arg))
    return result


def render(spec):
    base = spec[:-5]
    video = base + ".mp4"
    if not os.path.exists(video):
        os.makedirs(base, exist_ok=True)
        run([TAGTRAIL, "render", "sequence", spec, "-o", base, "--jsonl", "--no-frames", "--video", video, "--parallel"],
            stdout=subprocess.DEVNULL)
    return video, os.path.join(base, "truth.jsonl")


def read_truth(path):
    robots, markers = [], None
    for line in open(path):
        t = json.loads(line)
        r = t["robot"]["t_world_robot"]
        robots.append((r["tvec"][0], r["tvec"][1], r["rvec"][2]))
        if markers is None:
            markers = {m["id"]: np.array(m["corners_world"], np.float64) for m in t["markers"]
                       if m["dictionary"] == "DICT_5X5_250" and m["plane"] == 0}
    return robots, markers


def opencv_detector(dict_id):
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(dict_id), params)


def opencv_calibrate(pan, markers):
    det = opencv_detector(cv2.aruco.DICT_5X5_250)
    cap = cv2.VideoCapture(pan)
    obj, img = [], []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = det.detectMarkers(gray)
        if ids is None:
            continue
        o, q = [], []
        for c, i in zip(corners, ids.ravel()):
            if int(i) in markers:
                o.append(markers[int(i)])
                q.append(c.reshape(4, 2))
        if len(o) >= 4:
            obj.append(np.concatenate(o).astype(np.float32))
            img.append(np.concatenate(q).astype(np.float32))
    rms, k, d, _, _ = cv2.calibrateCamera(obj, img, (W, H), None, None)
    return k, d.ravel(), rms, len(obj)


def opencv_localize(video, markers, k, d, robot_side, height):
    det = opencv_detector(cv2.aruco.DICT_5X5_250)
    rdet = opencv_detector(cv2.aruco.DICT_7X7_50)
    cap = cv2.VideoCapture(video)
    out = {}
    n = 0
    t0 = time.perf_counter()
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        idx = n
        n += 1
        corners, ids, _ = det.detectMarkers(gray)
        if ids is None:
            continue
        o, q = [], []
        for c, i in zip(corners, ids.ravel()):
            if int(i) in markers:
                o.append(markers[int(i)])
                q.append(c.reshape(4, 2))
        if not o:
            continue
        ok, rvec, tvec = cv2.solvePnP(np.concatenate(o), np.concatenate(q).astype(np.float64), k, d,
                                      flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok:
            continue
        rc, rids, _ = rdet.detectMarkers(gray)
        if rids is None or 0 not in rids.ravel():
            continue
        c = rc[list(rids.ravel()).index(0)].reshape(4, 2).astype(np.float64)
        r, _ = cv2.Rodrigues(rvec)
        centre = -r.T @ tvec.ravel()
        rays = cv2.undistortPoints(c.reshape(-1, 1, 2), k, d).reshape(-1, 2)
        pts = []
        for x, y in rays:
            v = r.T @ np.array([x, y, 1.0])
            s = (height - centre[2]) / v[2]
            pts.append(centre + s * v)
        pts = np.array(pts)
        p = pts.mean(0)
        up = (pts[0] + pts[1]) / 2 - (pts[3] + pts[2]) / 2
        out[idx] = (p[0], p[1], math.atan2(up[1], up[0]))
    return out, n / (time.perf_counter() - t0)


def ours(pan, video, layout, fixed, out_dir, tag):
    cam = os.path.join(out_dir, f"{tag}_camera.yml")
    if not os.path.exists(cam):
        run([TAGTRAIL, "calibrate", "arena", "--layout", layout, pan, "-o", cam], stderr=subprocess.DEVNULL)
    trace = os.path.join(out_dir, f"{tag}_{'fixed' if fixed else 'frame'}.json")
    cmd = [TAGTRAIL, "localize", "--arena", layout, "--camera", cam, "--video", video,
           "-o", trace[:-5] + ".csv", "--json", trace, "--quiet"] + (["--fixed-camera"] if fixed else [])
    t0 = time.perf_counter()
    run(cmd, stderr=subprocess.DEVNULL)
    dt = time.perf_counter() - t0
    doc = json.load(open(trace))
    est = {r["frame"]: (r["raw"]["x"], r["raw"]["y"], r["raw"]["heading"]) for r in doc["records"] if r["status"] == "ok"}
    return est, len(doc["records"]) / dt


def errors(est, truth):
    pos, head = [], []
    for f, (x, y, h) in est.items():
        tx, ty, th = truth[f]
        pos.append(math.hypot(x - tx, y - ty) * 100)
        d = (h - th + math.pi) % (2 * math.pi) - math.pi
        head.append(abs(math.degrees(d)))
    if not pos:
        return float("nan"), float("nan"), float("nan"), 0
    return float(np.mean(pos)), float(np.max(pos)), float(np.mean(head)), len(pos)


def main():
    global TAGTRAIL
    TAGTRAIL = sys.argv[1]
    out = sys.argv[2]
    quick = "--quick" in sys.argv
    os.makedirs(out, exist_ok=True)
    print(f"OpenCV {cv2.__version__}; 1080p, {math.degrees(HFOV):.0f}° FOV, Brown-Conrady distortion, H.264")
    for arena, variant, pan_spec, tri_spec, layout in scenes(out, quick):
        pan, _ = render(pan_spec)
        video, truth_path = render(tri_spec)
        truth, markers = read_truth(truth_path)
        k, d, rms, views = opencv_calibrate(pan, markers)
        cv_est, cv_fps = opencv_localize(video, markers, k, d, 0.09, 0.105)
        tag = arena
        rows = [("OpenCV", errors(cv_est, truth), cv_fps)]
        for fixed in (False, True):
            est, fps = ours(pan, video, layout, fixed, out, tag)
            rows.append(("tagtrail" + (" --fixed-camera" if fixed else ""), errors(est, truth), fps))
        print(f"\n{arena} arena, {variant} ({len(truth)} frames; OpenCV calibrated on {views} views, RMS {rms:.3f} px)")
        print(f"  {'pipeline':<26} {'frames':>6} {'mean cm':>9} {'max cm':>9} {'heading°':>9} {'fps':>7}")
        for name, (mean, mx, hd, n), fps in rows:
            print(f"  {name:<26} {n:>6} {mean:>9.4f} {mx:>9.4f} {hd:>9.4f} {fps:>7.1f}")


if __name__ == "__main__":
    main()
