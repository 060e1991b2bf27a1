#!/usr/bin/python3
"""The same DevNet architecture as devo's LibTorch modules, in PyTorch eager (Debian's
python3-torch and python3-torchvision), timed the same way as bench/net_bench: median of N
runs after 2 warm-ups, batch 1, torch.inference_mode, the given thread count.

Architecture (as core/net): torchvision ResNet-18/50 trunk, (x - 0.45) / 0.225; Monodepth2
decoder (16..256 channels, ELU, reflection pad, nearest upsampling) with K-channel density
heads and the plane embedding (E = 7 per plane) concatenated to the skip inputs; volume
rendering of scale 0 with normalised weights; the pose net on the 6-channel pair with the
8-output head.

usage: bench_devnet_pytorch.py [--threads 2] [--repeat 10] [--json FILE] [--channels-last 0|1]
"""
import argparse
import json
import math
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision


class Trunk(nn.Module):
    def __init__(self, layers, in_ch):
        super().__init__()
        net = {18: torchvision.models.resnet18, 50: torchvision.models.resnet50}[layers](weights=None)
        if in_ch != 3:
            net.conv1 = nn.Conv2d(in_ch, 64, 7, 2, 3, bias=False)
        self.encoder = net
        self.ch = [64, 64, 128, 256, 512] if layers == 18 else [64, 256, 512, 1024, 2048]

    def forward(self, x):
        e = self.encoder
        x = (x - 0.45) / 0.225
        f = [e.relu(e.bn1(e.conv1(x)))]
        f.append(e.layer1(e.maxpool(f[-1])))
        f.append(e.layer2(f[-1]))
        f.append(e.layer3(f[-1]))
        f.append(e.layer4(f[-1]))
        return f


class Conv3x3(nn.Module):
    def __init__(self, i, o):
        super().__init__()
        self.conv = nn.Conv2d(i, o, 3)

    def forward(self, x):
        return self.conv(F.pad(x, (1, 1, 1, 1), mode="reflect"))


class Decoder(nn.Module):
    def __init__(self, enc_ch, planes, freqs=3):
        super().__init__()
        self.planes, self.freqs = planes, freqs
        dec = [16, 32, 64, 128, 256]
        embed = planes * (1 + 2 * freqs)
        self.up0, self.up1 = nn.ModuleList(), nn.ModuleList()
        for i in range(4, -1, -1):
            self.up0.append(Conv3x3(enc_ch[-1] if i == 4 else dec[i + 1], dec[i]))
            self.up1.append(Conv3x3(dec[i] + (enc_ch[i - 1] + embed if i > 0 else 0), dec[i]))
        self.heads = nn.ModuleList([Conv3x3(dec[s], planes) for s in range(4)])

    def forward(self, f, q, scales=4):
        parts = [q] + [g(2 ** l * math.pi * q) for l in range(self.freqs) for g in (torch.sin, torch.cos)]
        e = torch.cat(parts, 1)
        x, out = f[4], {}
        for n, i in enumerate(range(4, -1, -1)):
            x = F.elu(self.up0[n](x))
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            if i > 0:
                s = f[i - 1]
                x = torch.cat([x, s, e[:, :, None, None].expand(-1, -1, s.shape[2], s.shape[3])], 1)
            x = F.elu(self.up1[n](x))
            if i < scales:
                out[i] = F.relu(self.heads[i](x)) + 1e-8
        return out


def render(sigma, z, ray):
    gaps = torch.cat([z[:, 1:] - z[:, :-1], torch.full_like(z[:, :1], 1e3)], 1)[:, :, None, None]
    od = sigma * gaps * ray
    alpha = 1 - torch.exp(-od)
    trans = torch.exp(-(torch.cumsum(od, 1) - od))
    w = trans * alpha
    zz = z[:, :, None, None]
    ws = w.sum(1, keepdim=True)
    depth = (w * zz).sum(1, keepdim=True) / (ws + 1e-5)
    mean = (w * zz).sum(1, keepdim=True) / ws.clamp_min(1e-5)
    unc = torch.sqrt(((w * (zz - mean) ** 2).sum(1, keepdim=True) / ws.clamp_min(1e-5)).clamp_min(1e-12))
    return depth, unc


class PoseDecoder(nn.Module):
    def __init__(self, ch):
        super().__init__()
        self.net = nn.ModuleList([nn.Conv2d(ch, 256, 1), nn.Conv2d(256, 256, 3, padding=1),
                                  nn.Conv2d(256, 256, 3, padding=1), nn.Conv2d(256, 8, 1)])

    def forward(self, x):
        for c in self.net[:3]:
            x = F.relu(c(x))
        return self.net[3](x).mean((2, 3)) * 0.01


def time_ms(fn, repeat):
    """Median and best of `repeat` runs after 2 warm-ups (as bench/net_bench)."""
    for _ in range(2):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), min(times)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=10)
    p.add_argument("--json")
    p.add_argument("--channels-last", type=int, default=1, help="NHWC layout, as devo runs inference")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    runs = []
    print(f"{'resnet':6s} {'size':9s} {'net':6s} {'ms/frame':>10s} {'best':>8s}")
    with torch.inference_mode():
        for layers in (18, 50):
            for h, w in ((192, 640), (320, 1024)):
                torch.manual_seed(0)
                enc, dec = Trunk(layers, 3).eval(), None
                dec = Decoder(enc.ch, 24).eval()
                penc, pdec = Trunk(18, 6).eval(), PoseDecoder(512).eval()
                img, pair = torch.rand(1, 3, h, w), torch.rand(1, 6, h, w)
                if a.channels_last:
                    fmt = torch.channels_last
                    enc, dec, penc, pdec = (m.to(memory_format=fmt) for m in (enc, dec, penc, pdec))
                    img, pair = img.to(memory_format=fmt), pair.to(memory_format=fmt)
                near, far = 1 / 0.1, 1 / 100.0
                disp = near - (torch.arange(24.0) + 0.5) * (near - far) / 24
                z, q = (1 / disp)[None], ((disp - far) / (near - far))[None]
                fx, fy, cx, cy = 0.58 * w, 1.92 * h, 0.5 * w - 0.5, 0.5 * h - 0.5
                u = torch.arange(w, dtype=torch.float64)[None]
                v = torch.arange(h, dtype=torch.float64)[:, None]
                ray = torch.sqrt(((u - cx) / fx) ** 2 + ((v - cy) / fy) ** 2 + 1).float()[None, None]

                def depth():  # inference renders scale 0 only, so only its head runs (as devo)
                    return render(dec(enc(img), q, scales=1)[0], z, ray)

                def pose():
                    return pdec(penc(pair)[-1])

                for name, fn in (("depth", depth), ("pose", pose)):
                    ms, best = time_ms(fn, a.repeat)
                    print(f"R{layers:<5d} {w:4d}x{h:<4d} {name:6s} {ms:10.1f} {best:8.1f}")
                    runs.append({"net": name, "resnet": layers, "height": h, "width": w, "ms": ms,
                                 "best_ms": best})
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"threads": a.threads, "runs": runs}, fh, indent=2)


if __name__ == "__main__":
    main()
