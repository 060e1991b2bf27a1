#!/usr/bin/env python3
"""Where a trajectory's error comes from, segment by segment (KITTI-format poses, the same
frames as the ground truth): per consecutive step, the rotation error, the direction of travel
(signed: its lateral and vertical angle against the ground truth's, in the earlier camera's
frame, x right, y down), and the step length against the ground truth's (divided by the median
ratio over the whole trajectory, so that 1 is the trajectory's own scale). Each line averages
one segment of N steps and gives the ground truth's turn (yaw a step) beside it.

  tools/trajectory_segments.py GT_POSES EST_POSES [N=25]
"""
import sys

import numpy as np


def load(path):
    a = np.loadtxt(path, ndmin=2)
    if a.shape[1] != 12:
        sys.exit(f"{path}: expected 12 numbers a line (KITTI poses), found {a.shape[1]}")
    out = np.tile(np.eye(4), (len(a), 1, 1))
    out[:, :3, :] = a.reshape(-1, 3, 4)
    return out


def angle_deg(r):
    return np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    gt, est = load(sys.argv[1]), load(sys.argv[2])
    seg = int(sys.argv[3]) if len(sys.argv) > 3 else 25
    n = min(len(gt), len(est))
    if n < 2:
        sys.exit("fewer than two poses in common")
    rot, lat, ver, ratio, yaw = [], [], [], [], []
    for i in range(n - 1):
        g = np.linalg.inv(gt[i]) @ gt[i + 1]
        e = np.linalg.inv(est[i]) @ est[i + 1]
        rot.append(angle_deg(g[:3, :3].T @ e[:3, :3]))
        tg, te = g[:3, 3], e[:3, 3]
        lat.append(np.degrees(np.arctan2(te[0], te[2]) - np.arctan2(tg[0], tg[2])))
        ver.append(np.degrees(np.arctan2(te[1], te[2]) - np.arctan2(tg[1], tg[2])))
        ratio.append(np.linalg.norm(te) / max(np.linalg.norm(tg), 1e-9))
        yaw.append(np.degrees(np.arctan2(g[0, 2], g[2, 2])))
    rot, lat, ver, ratio, yaw = map(np.array, (rot, lat, ver, ratio, yaw))
    ratio /= np.median(ratio)
    print(f"{'steps':>9s} {'rot err':>8s} {'lateral':>8s} {'vertical':>8s} {'length':>7s} "
          f"{'gt yaw':>7s}   (deg a step; length: against the trajectory's own scale)")
    for i in range(0, n - 1, seg):
        s = slice(i, min(i + seg, n - 1))
        print(f"{i:4d}-{s.stop:<4d} {rot[s].mean():8.3f} {lat[s].mean():+8.2f} {ver[s].mean():+8.2f} "
              f"{ratio[s].mean():7.3f} {yaw[s].mean():+7.2f}")
    print(f"{'all':>9s} {rot.mean():8.3f} {lat.mean():+8.2f} {ver.mean():+8.2f} "
          f"{ratio.std():7.3f} (length: its standard deviation)")


if __name__ == "__main__":
    main()
