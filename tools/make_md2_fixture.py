#!/usr/bin/python3
"""Writes a Monodepth2-format weight folder with seeded random values (no download: the
layout is what matters), for the import test: encoder.pth (torchvision ResNet-18 under
"encoder." plus height/width/use_stereo), depth.pth (decoder.0-13), pose_encoder.pth
(6-channel conv1) and pose.pth (net.0-3, 12 outputs), all as OrderedDicts, and
checksums.json with the sum of a few tensors to compare after import.

usage: make_md2_fixture.py OUT_DIR
"""
import collections
import json
import pathlib
import sys

import torch
import torchvision


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    enc = torchvision.models.resnet18(weights=None)
    state = collections.OrderedDict(("encoder." + k, v) for k, v in enc.state_dict().items() if not k.startswith("fc."))
    state["height"], state["width"], state["use_stereo"] = 192, 640, False
    torch.save(state, out / "encoder.pth")
    enc_ch, dec_ch = [64, 64, 128, 256, 512], [16, 32, 64, 128, 256]
    depth = collections.OrderedDict()
    idx = 0
    for i in range(4, -1, -1):
        cin = enc_ch[-1] if i == 4 else dec_ch[i + 1]
        for cin_j in (cin, dec_ch[i] + (enc_ch[i - 1] if i > 0 else 0)):
            depth[f"decoder.{idx}.conv.conv.weight"] = torch.randn(dec_ch[i], cin_j, 3, 3)
            depth[f"decoder.{idx}.conv.conv.bias"] = torch.randn(dec_ch[i])
            idx += 1
    for s in range(4):
        depth[f"decoder.{idx}.conv.weight"] = torch.randn(1, dec_ch[s], 3, 3)
        depth[f"decoder.{idx}.conv.bias"] = torch.randn(1)
        idx += 1
    torch.save(depth, out / "depth.pth")
    penc = torchvision.models.resnet18(weights=None)
    penc.conv1 = torch.nn.Conv2d(6, 64, 7, 2, 3, bias=False)
    pstate = collections.OrderedDict(("encoder." + k, v) for k, v in penc.state_dict().items() if not k.startswith("fc."))
    torch.save(pstate, out / "pose_encoder.pth")
    pose = collections.OrderedDict()
    for j, (o, i, k) in enumerate(((256, 512, 1), (256, 256, 3), (256, 256, 3), (12, 256, 1))):
        pose[f"net.{j}.weight"] = torch.randn(o, i, k, k)
        pose[f"net.{j}.bias"] = torch.randn(o)
    torch.save(pose, out / "pose.pth")
    sums = {
        "depth_encoder.encoder.layer1.0.conv1.weight": float(state["encoder.layer1.0.conv1.weight"].double().sum()),
        "depth_encoder.encoder.bn1.running_var": float(state["encoder.bn1.running_var"].double().sum()),
        "depth_decoder.decoder.0.conv.conv.weight": float(depth["decoder.0.conv.conv.weight"].double().sum()),
        "depth_decoder.decoder.1.conv.conv.weight": float(depth["decoder.1.conv.conv.weight"].double().sum()),
        "pose_encoder.encoder.conv1.weight": float(pstate["encoder.conv1.weight"].double().sum()),
        "pose_decoder.net.3.weight": float(pose["net.3.weight"][:6].double().sum()),
    }
    (out / "checksums.json").write_text(json.dumps(sums, indent=2) + "\n")


if __name__ == "__main__":
    main()
