#!/usr/bin/python3
"""Makes examples/synthetic_gt.txt and examples/synthetic_est.txt, the bundled example that
`devo demo` evaluates until the odometry pipeline lands.

The ground truth is a 1.3 km car-like drive at ~1 m a frame (curves of both signs, gentle
height changes); the estimate integrates its relative motions with seeded noise, a slow yaw
drift and a scale of 0.5, as a monocular system without metric scale would. Seeded: running
it again gives the same files byte for byte.
"""
import pathlib

import numpy as np


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def axis_angle(v):
    a = np.linalg.norm(v)
    if a < 1e-15:
        return np.eye(3)
    k = v / a
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


def main():
    rng = np.random.default_rng(2022)
    n = 1300
    gt = []
    yaw, pos = 0.0, np.zeros(3)
    for i in range(n):
        yaw += 0.03 * np.sin(i / 90.0) + (0.025 if 400 <= i < 460 else 0.0)
        r = rot_y(yaw)
        t = np.eye(4)
        t[:3, :3], t[:3, 3] = r, pos
        gt.append(t)
        pos = pos + r @ np.array([0.0, 0.02 * np.sin(i / 50.0), 1.0 + 0.2 * np.sin(i / 200.0)])
    est = [np.eye(4)]
    for i in range(1, n):
        rel = np.linalg.inv(gt[i - 1]) @ gt[i]
        noise = axis_angle(rng.normal(0, 4e-4, 3) + np.array([0, 1.5e-4, 0]))
        step = np.eye(4)
        step[:3, :3] = rel[:3, :3] @ noise
        step[:3, 3] = 0.5 * (rel[:3, 3] * 1.003 + rng.normal(0, 0.01, 3))
        est.append(est[-1] @ step)
    out = pathlib.Path(__file__).resolve().parent.parent / "examples"
    out.mkdir(exist_ok=True)
    for name, poses in (("synthetic_gt.txt", gt), ("synthetic_est.txt", est)):
        with open(out / name, "w") as fh:
            for p in poses:
                fh.write(" ".join(f"{v:.9e}" for v in p[:3, :4].reshape(-1)) + "\n")


if __name__ == "__main__":
    main()
