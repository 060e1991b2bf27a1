#!/usr/bin/python3
"""Independent NumPy implementation of the trajectory metrics of docs/evaluation.md.

Written from the metric definitions (KITTI devkit, evo's Umeyama/ATE/RPE), not from devo's
C++ code, so that tests can compare the two and benchmarks can time them side by side.
Only KITTI 12-number files matched by line are supported.

usage: traj_eval_numpy.py GT EST [--align none|se3|sim3|scale] [--precision float|double]
                          [--json FILE] [--repeat N]
"""
import argparse
import json
import sys
import time

import numpy as np


def load_kitti(path):
    data = np.loadtxt(path, dtype=np.float64, ndmin=2)
    if data.shape[1] != 12:
        raise SystemExit(f"{path}: expected 12 numbers a line")
    poses = np.tile(np.eye(4), (data.shape[0], 1, 1))
    poses[:, :3, :4] = data.reshape(-1, 3, 4)
    return poses


def umeyama(x, y, with_scale):
    """x, y: 3 x n; returns c, R, t with y ~ c R x + t."""
    n = x.shape[1]
    mx, my = x.mean(axis=1), y.mean(axis=1)
    sigma_x = ((x - mx[:, None]) ** 2).sum() / n
    cov = (y - my[:, None]) @ (x - mx[:, None]).T / n
    u, d, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    c = np.trace(np.diag(d) @ s) / sigma_x if with_scale else 1.0
    return c, r, my - c * r @ mx


def align(gt, est, mode):
    x, y = est[:, :3, 3].T, gt[:, :3, 3].T
    if mode == "none":
        return est.copy(), 1.0
    if mode == "scale":
        c = (x * y).sum() / (x * x).sum()
        out = est.copy()
        out[:, :3, 3] *= c
        return out, c
    c, r, t = umeyama(x, y, mode == "sim3")
    out = est.copy()
    out[:, :3, :3] = r @ est[:, :3, :3]
    out[:, :3, 3] = (c * (r @ x)).T + t
    return out, c


def kitti_errors(gt, est, precision):
    f = np.float32 if precision == "float" else np.float64
    steps = np.linalg.norm((gt[1:, :3, 3] - gt[:-1, :3, 3]).astype(f), axis=1).astype(f)
    dist = np.zeros(len(gt), dtype=f)
    for i in range(1, len(gt)):  # sequential accumulation in the chosen precision
        dist[i] = f(dist[i - 1] + steps[i - 1])
    out = []
    for first in range(0, len(gt), 10):
        for length in (100, 200, 300, 400, 500, 600, 700, 800):
            ln = f(length)
            beyond = np.nonzero(dist[first:] > f(dist[first] + ln))[0]
            if len(beyond) == 0:
                continue
            last = first + beyond[0]
            e = np.linalg.inv(np.linalg.inv(est[first]) @ est[last]) @ (
                np.linalg.inv(gt[first]) @ gt[last])
            a, b, c = f(e[0, 0]), f(e[1, 1]), f(e[2, 2])
            dd = f(0.5 * (f(a + b + c) - 1.0))
            r = f(np.arccos(max(min(dd, f(1)), f(-1))))
            t = f(np.sqrt(f(e[0, 3]) ** 2 + f(e[1, 3]) ** 2 + f(e[2, 3]) ** 2))
            out.append((f(r / ln), f(t / ln)))
    return out


def evaluate(gt, est, mode, precision):
    est_a, scale = align(gt, est, mode)
    segs = kitti_errors(gt, est_a, precision)
    f = np.float32 if precision == "float" else np.float64
    if segs:
        r_sum, t_sum = f(0), f(0)
        for r, t in segs:
            r_sum, t_sum = f(r_sum + r), f(t_sum + t)
        t_err = float(t_sum / f(len(segs))) * 100.0
        r_err = float(r_sum / f(len(segs))) * 180.0 / np.pi * 100.0
    else:
        t_err = r_err = None
    ate = np.linalg.norm(est_a[:, :3, 3] - gt[:, :3, 3], axis=1)
    rel_gt = np.linalg.inv(gt[:-1]) @ gt[1:]
    rel_est = np.linalg.inv(est_a[:-1]) @ est_a[1:]
    e = np.linalg.inv(rel_gt) @ rel_est
    rpe_t = np.linalg.norm(e[:, :3, 3], axis=1)
    # Rotation angle as atan2(sin, cos) (accurate for small angles, like evo's scipy magnitude).
    r = e[:, :3, :3]
    sin = 0.5 * np.linalg.norm(np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0],
                                         r[:, 1, 0] - r[:, 0, 1]], axis=1), axis=1)
    cos = 0.5 * (np.trace(r, axis1=1, axis2=2) - 1)
    rpe_r = np.degrees(np.arctan2(sin, cos))
    return {
        "frames": len(gt),
        "alignment": {"mode": mode, "scale": float(scale)},
        "kitti": {"segments": len(segs), "t_err_percent": t_err, "r_err_deg_per_100m": r_err},
        "ate": {"rmse_m": float(np.sqrt((ate ** 2).mean())), "mean_m": float(ate.mean()),
                "median_m": float(np.median(ate)), "max_m": float(ate.max())},
        "rpe": {"delta_frames": 1, "trans_rmse_m": float(np.sqrt((rpe_t ** 2).mean())),
                "rot_rmse_deg": float(np.sqrt((rpe_r ** 2).mean()))},
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("gt")
    p.add_argument("est")
    p.add_argument("--align", default="none", choices=["none", "se3", "sim3", "scale"])
    p.add_argument("--precision", default="float", choices=["float", "double"])
    p.add_argument("--json")
    p.add_argument("--repeat", type=int, default=1, help="time this many evaluations")
    a = p.parse_args()
    gt, est = load_kitti(a.gt), load_kitti(a.est)
    if len(gt) != len(est):
        raise SystemExit("ground truth and estimate differ in length")
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        result = evaluate(gt, est, a.align, a.precision)
        times.append(time.perf_counter() - t0)
    result["seconds_median"] = float(np.median(times))
    text = json.dumps(result, indent=2)
    if a.json:
        with open(a.json, "w") as fh:
            fh.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    sys.exit(main())
