#!/usr/bin/env python3
"""Depth from a KITTI odometry sequence's stereo pairs (OpenCV semi-global matching), written as
KITTI depth PNGs (uint16, metres x 256, 0 = none) into OUT_SEQ/depth_2/, beside links to the
sequence's images, calib.txt and times.txt: a sequence folder that `devo run` reads with
`oracle_depth: true`. It measures what the backend does with depth it can trust (the ceiling
that a better depth network would reach); devo itself stays monocular.

With --compare DEPTH_DIR (devo depth's NNNNNN_depth.png of the left images), it prints instead
the median ratio stereo / network per image region and frame: where the network's depth is off
(with --truth, against SEQ_DIR/depth_2/ instead, a synthetic sequence's exact depth; images
image_2/).

  tools/stereo_depth.py SEQ_DIR OUT_SEQ [--max-depth 40]
  tools/stereo_depth.py SEQ_DIR - --compare DEPTH_DIR [--truth]
"""
import argparse
import os
import re
import sys

import cv2
import numpy as np


def read_calib(seq):
    """fx and the stereo baseline (m) from calib.txt's P0 and P1."""
    rows = {}
    with open(os.path.join(seq, "calib.txt")) as f:
        for line in f:
            key, _, values = line.partition(":")
            if values.strip():
                rows[key.strip()] = np.array([float(v) for v in values.split()]).reshape(3, 4)
    if "P0" not in rows or "P1" not in rows:
        sys.exit(f"{seq}/calib.txt: no P0/P1 rows")
    fx = rows["P0"][0, 0]
    return fx, -rows["P1"][0, 3] / rows["P1"][0, 0]


def stereo_depth(seq, name, fx, baseline, max_depth):
    """Depth (m, 0 = none) of image_0/name from its pair in image_1/."""
    left = cv2.imread(os.path.join(seq, "image_0", name), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(os.path.join(seq, "image_1", name), cv2.IMREAD_GRAYSCALE)
    if left is None or right is None:
        sys.exit(f"{seq}: cannot read the stereo pair {name}")
    sgbm = cv2.StereoSGBM_create(minDisparity=0, numDisparities=128, blockSize=7, P1=8 * 49,
                                 P2=32 * 49, uniquenessRatio=15, speckleWindowSize=100,
                                 speckleRange=2, mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    disparity = sgbm.compute(left, right).astype(np.float32) / 16.0
    depth = np.where(disparity > 3, fx * baseline / np.maximum(disparity, 1e-3), 0)
    depth[depth > max_depth] = 0  # far matches are a pixel or less of disparity
    return depth


def exact_depth(seq, name, max_depth):
    """A synthetic sequence's depth_2/name (m, 0 = none)."""
    z = cv2.imread(os.path.join(seq, "depth_2", name), cv2.IMREAD_UNCHANGED)
    if z is None:
        sys.exit(f"{seq}/depth_2/{name}: cannot read")
    z = z.astype(np.float32) / 256.0
    z[z > max_depth] = 0
    return z


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("seq", help="KITTI odometry sequence folder (image_0, image_1, calib.txt)")
    ap.add_argument("out", help="sequence folder to write (- with --compare)")
    ap.add_argument("--max-depth", type=float, default=40.0)
    ap.add_argument("--compare", help="folder of devo depth's NNNNNN_depth.png to compare")
    ap.add_argument("--truth", action="store_true",
                    help="compare against SEQ_DIR/depth_2 (exact depth) instead of stereo")
    a = ap.parse_args()
    if a.truth and not a.compare:
        sys.exit("--truth needs --compare")
    images = "image_2" if a.truth else "image_0"
    fx, baseline = (0, 0) if a.truth else read_calib(a.seq)
    names = sorted(n for n in os.listdir(os.path.join(a.seq, images)) if n.endswith(".png"))
    if a.compare:
        names = [n for n in names
                 if os.path.exists(os.path.join(a.compare, n.replace(".png", "_depth.png")))]
        if not names:
            sys.exit(f"{a.compare}: no NNNNNN_depth.png of {a.seq}/{images}'s frames")
        regions = ("upper 60 %", "lower 40 %", "left third", "right third", "all")
        print("frame   " + "  ".join(f"{r:>11s}" for r in regions) +
              f"   ({'truth' if a.truth else 'stereo'} / network)")
        per_region = {r: [] for r in regions}
    else:
        os.makedirs(os.path.join(a.out, "depth_2"), exist_ok=True)
        for item in ("image_0", "image_1"):
            link = os.path.join(a.out, item)
            if not os.path.lexists(link):
                os.symlink(os.path.abspath(os.path.join(a.seq, item)), link)
        for item in ("calib.txt", "times.txt"):
            with open(os.path.join(a.seq, item)) as src, open(os.path.join(a.out, item), "w") as dst:
                dst.write(src.read())
    for name in names:
        z = exact_depth(a.seq, name, a.max_depth) if a.truth else \
            stereo_depth(a.seq, name, fx, baseline, a.max_depth)
        if not a.compare:
            cv2.imwrite(os.path.join(a.out, "depth_2", name), (z * 256).astype(np.uint16))
            continue
        net = cv2.imread(os.path.join(a.compare, name.replace(".png", "_depth.png")),
                         cv2.IMREAD_UNCHANGED).astype(np.float32) / 256.0
        if net.shape != z.shape:
            net = cv2.resize(net, (z.shape[1], z.shape[0]), interpolation=cv2.INTER_NEAREST)
        h, w = z.shape
        rows, cols = np.mgrid[0:h, 0:w]
        ok = (z > 0) & (net > 0)
        masks = (rows < 0.6 * h, rows >= 0.6 * h, cols < w / 3, cols >= 2 * w / 3, rows >= 0)
        line = []
        for region, m in zip(regions, masks):
            m = m & ok
            ratio = float(np.median(z[m] / net[m])) if m.sum() > 100 else float("nan")
            per_region[region].append(ratio)
            line.append(f"{ratio:11.3f}")
        print(f"{re.sub(r'.png$', '', name)}  " + "  ".join(line))
    if a.compare:
        print("median  " + "  ".join(f"{np.nanmedian(per_region[r]):11.3f}" for r in regions))
    else:
        print(f"{len(names)} stereo depth maps -> {a.out}/depth_2 (fx {fx:.1f}, baseline "
              f"{baseline:.3f} m, up to {a.max_depth:g} m)")


if __name__ == "__main__":
    main()
