"""Camera plugin: marker-tracking time per frame and accuracy, fiducial pose accuracy and speed.

Usage: python benchmarks/bench_camera.py [--frames 300]
- tracking: 640 x 480 generated gel frames (blur, noise, vignetting, shading), one OpenCV thread
  (cv2.setNumThreads(1)), grids 9 x 11, 20 x 20 and 30 x 30; per-frame time of
  MarkerTracker.track (detection, assignment, refinement, fill), and the RMS displacement error
  against the generator's ground truth, clean and noisy;
- fiducials: 2 x 2 boards of 30 mm markers at 0.3-0.6 m with random tilts (R_HO error), and a
  single near-frontal 30 mm marker (how often the ambiguity check flags it; how often a flip
  would have passed as reliable with the reprojection-ratio test alone).
"""
import argparse
import os
import platform
import time

import cv2
import numpy as np

from tacframe.geometry import angle_deg, rpy_world
from tacframe_camera import synth as sy
from tacframe_camera.fiducial import BodyTracker, MarkerPlacement, make_detector, parse_markers
from tacframe_camera.tracker import MarkerTracker

NOISY = dict(blur_sigma_px=0.8, noise_std=4.0, vignetting=0.3, shading=0.2)


def tracking(rows, cols, frames, **spec):
    radius = {30: 2.6}.get(rows, 3.5)
    s = sy.GelImageSpec(rows=rows, cols=cols, radius_px=radius, **spec)
    r = sy.GelRenderer(s)
    ref = r.render()
    tr = MarkerTracker(rows, cols)
    lat = tr.set_reference(ref.image)
    c = (s.width / 2, s.height / 2)
    shown = [r.render(f) for f in (sy.shear(0.12 * k * s.pitch_px, 0.05 * k * s.pitch_px)
                                   for k in range(1, 9))]
    errs = []
    for g in shown:                       # accuracy: a ramp the tracker follows
        pos, _ = tr.track(g.image)
        e = (pos - lat.ref_px) - (g.truth_px - ref.truth_px)
        errs.append(np.sqrt((e ** 2).sum(axis=1).mean()))
    times = []
    twist = [r.render(sy.twist(a, c, 150)).image for a in np.linspace(-1.0, 1.0, 6)]
    tr.set_reference(ref.image)
    for k in range(frames):               # speed: small back-and-forth motion, as in contact
        img = twist[k % len(twist)]
        t0 = time.perf_counter()
        tr.track(img)
        times.append(time.perf_counter() - t0)
    ms = np.array(times) * 1e3
    return np.percentile(ms, 50), np.percentile(ms, 99), float(np.mean(errs)), float(np.max(errs))


def board_accuracy(views=60):
    K = sy.SYNTH_K
    det = make_detector(sy.SYNTH_DICT)
    face = rpy_world(np.radians([0, 0, 90]))
    rng = np.random.default_rng(11)
    d = getattr(cv2.aruco, sy.SYNTH_DICT)
    errs, t_ms = [], []
    for k in range(views):
        bodies = []
        for first, x in ((10, -0.05), (0, 0.05)):
            R = rpy_world(np.radians(rng.uniform(-30, 30, 3))) @ face
            bodies.append((sy.board_markers(first), R, np.array([x, 0.0, 0.0])))
        R_CW, t_CW = sy.look_at([rng.normal(0, 0.05), -rng.uniform(0.3, 0.6),
                                 rng.normal(0, 0.05)], [0, 0, 0])
        planes = []
        for markers, R, t in bodies:
            for m in markers:
                tex, scale = sy.marker_texture(d, m["id"])
                planes.append((tex, sy.marker_corners(m["size_m"], R, t, m["position_m"],
                                                      np.eye(3), scale)))
        img = sy.render_scene(K, R_CW, t_CW, planes, noise_std=2.0, blur_sigma_px=0.6, seed=k)
        hand = BodyTracker(parse_markers(sy.board_markers(10), "h"))
        obj = BodyTracker(parse_markers(sy.board_markers(0), "o"))
        t0 = time.perf_counter()
        corners, ids, _ = det.detectMarkers(img)
        h, o = hand.estimate(corners, ids, K, np.zeros(5)), obj.estimate(corners, ids, K,
                                                                         np.zeros(5))
        t_ms.append((time.perf_counter() - t0) * 1e3)
        if h is None or o is None:
            errs.append(np.inf)
            continue
        R_HO = h.R_CB.T @ o.R_CB
        truth = bodies[0][1].T @ bodies[1][1]
        errs.append(angle_deg(R_HO, truth))
    return float(np.median(errs)), float(np.percentile(errs, 95)), float(np.median(t_ms))


def single_marker_flips(views=200):
    K = sy.SYNTH_K
    det = make_detector(sy.SYNTH_DICT)
    face = rpy_world(np.radians([0, 0, 90]))
    d = getattr(cv2.aruco, sy.SYNTH_DICT)
    rng = np.random.default_rng(5)
    m = MarkerPlacement(7, 0.03)
    flagged = ratio_only_bad = seen = 0
    for k in range(views):
        tilt, az = rng.uniform(2, 20), rng.uniform(0, 360)
        R_WB = rpy_world(np.radians([0, az, 0])) @ rpy_world(np.radians([0, 0, tilt])) @ face
        R_CW, t_CW = sy.look_at([0, -rng.uniform(0.3, 0.6), 0], [0, 0, 0])
        tex, scale = sy.marker_texture(d, 7)
        img = sy.render_scene(K, R_CW, t_CW, [(tex, sy.marker_corners(0.03, R_WB, np.zeros(3),
                                                                      scale=scale))],
                              noise_std=3.0, blur_sigma_px=0.8, seed=k)
        corners, ids, _ = det.detectMarkers(img)
        if ids is None:
            continue
        seen += 1
        est = BodyTracker([m]).estimate(corners, ids, K, np.zeros(5))
        flagged += not est.reliable
        ratio_only = BodyTracker([m], near_frontal_deg=0.0).estimate(corners, ids, K, np.zeros(5))
        truth = R_CW @ R_WB
        _, rvecs, _, _ = cv2.solvePnPGeneric(m.corners_body(), corners[0].reshape(4, 2)
                                             .astype(np.float64), K, np.zeros(5),
                                             flags=cv2.SOLVEPNP_IPPE_SQUARE)
        sols = sorted((cv2.Rodrigues(r)[0] for r in rvecs),
                      key=lambda R: angle_deg(R, truth))
        if ratio_only.reliable and np.abs(ratio_only.R_CB - sols[0]).max() > 1e-9:
            ratio_only_bad += 1
    return seen, flagged, ratio_only_bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"OpenCV {cv2.__version__}, one OpenCV thread")
    for rows, cols in ((20, 20), (9, 11), (30, 30)):
        for name, spec in (("clean", {}), ("noisy", NOISY)):
            p50, p99, rms, worst = tracking(rows, cols, args.frames, **spec)
            print(f"track {rows:>2} x {cols:<2} {name}: p50 {p50:.2f} ms  p99 {p99:.2f} ms  "
                  f"RMS error {rms:.3f} px (worst frame {worst:.3f})")
    med, p95, ms = board_accuracy()
    print(f"fiducial boards (2 x 2 x 30 mm, 0.3-0.6 m, tilts ±30°): R_HO error median {med:.2f}°"
          f", p95 {p95:.2f}°; detect + 2 poses {ms:.2f} ms")
    seen, flagged, bad = single_marker_flips()
    print(f"single near-frontal marker (tilt 2-20°): {flagged}/{seen} flagged unreliable; "
          f"with the reprojection-ratio test alone {bad}/{seen} would have passed the wrong "
          f"solution as reliable")


if __name__ == "__main__":
    main()
