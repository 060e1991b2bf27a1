#!/usr/bin/python3
"""Rewrites Monodepth2-style PyTorch weight files so LibTorch can read them.

Monodepth2 (and DevNet's released code) save `encoder.pth`, `depth.pth`, `pose_encoder.pth`
and `pose.pth` as `collections.OrderedDict` state dicts, which `torch::pickle_load` cannot
read. This script loads each with Debian's python3-torch and saves a plain dict of tensors
(`<name>.pt`, torch.save's zip format); non-tensor entries (encoder.pth's height, width,
use_stereo) go to `<name>.json`. Then: devo import-weights --from OUT_DIR --out MODEL_DIR.

usage: convert_pth.py IN_DIR OUT_DIR
"""
import json
import pathlib
import sys

import torch

NAMES = ("encoder", "depth", "pose_encoder", "pose")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, dst = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    dst.mkdir(parents=True, exist_ok=True)
    found = 0
    for name in NAMES:
        path = src / f"{name}.pth"
        if not path.exists():
            continue
        state = torch.load(path, map_location="cpu")
        if not isinstance(state, dict):
            sys.exit(f"{path}: not a state dict (got {type(state).__name__})")
        tensors = {k: v.contiguous() for k, v in state.items() if torch.is_tensor(v)}
        other = {k: v for k, v in state.items() if not torch.is_tensor(v)}
        torch.save(dict(tensors), dst / f"{name}.pt")
        if other:
            (dst / f"{name}.json").write_text(json.dumps(other, default=str) + "\n")
        print(f"{path}: {len(tensors)} tensors -> {dst / (name + '.pt')}"
              + (f" (+ {sorted(other)} in {name}.json)" if other else ""))
        found += 1
    if found == 0:
        sys.exit(f"{src}: none of {', '.join(n + '.pth' for n in NAMES)} found")


if __name__ == "__main__":
    main()
