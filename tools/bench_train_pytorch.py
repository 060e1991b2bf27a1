#!/usr/bin/env python3
"""The training step of bench/train_bench.cpp in PyTorch eager (Debian's python3-torch), for
the side-by-side ratio: the same DevNet architecture (tools/bench_devnet_pytorch.py), depth on
the target with all four scales, source depths without gradient (M_o and L_d), pose on both
pairs, SSIM + L1 minimum reprojection with automask, M_o, brightness, smoothness, L_d from the
source volume (5-d grid_sample), backward and Adam.

  /usr/bin/python3 tools/bench_train_pytorch.py [--threads 2] [--steps 5]
"""
import argparse
import json
import math
import os
import sys
import time

import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_devnet_pytorch import Decoder, PoseDecoder, Trunk, render  # noqa: E402


def ssim(x, y):
    x, y = F.pad(x, (1, 1, 1, 1), mode="reflect"), F.pad(y, (1, 1, 1, 1), mode="reflect")
    p = lambda t: F.avg_pool2d(t, 3, 1)
    mx, my = p(x), p(y)
    sx, sy, sxy = p(x * x) - mx ** 2, p(y * y) - my ** 2, p(x * y) - mx * my
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    n = (2 * mx * my + c1) * (2 * sxy + c2)
    d = (mx ** 2 + my ** 2 + c1) * (sx + sy + c2)
    return torch.clamp((1 - n / d) / 2, 0, 1)


def pe(x, y):
    return 0.85 * ssim(x, y).mean(1, True) + 0.15 * (x - y).abs().mean(1, True)


def rot(aa):
    theta = aa.norm(dim=1, keepdim=True)
    axis = aa / (theta + 1e-7)
    c, s = torch.cos(theta)[:, :, None], torch.sin(theta)[:, :, None]
    k = torch.zeros(aa.shape[0], 3, 3)
    x, y, z = axis[:, 0], axis[:, 1], axis[:, 2]
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 0] = -z, y, z
    k[:, 1, 2], k[:, 2, 0], k[:, 2, 1] = -x, -y, x
    return torch.eye(3)[None] + s * k + (1 - c) * (k @ k)


def transform(aa, t, invert):
    r = rot(aa)
    m = torch.eye(4).repeat(aa.shape[0], 1, 1)
    if invert:
        rt = r.transpose(1, 2)
        m[:, :3, :3] = rt
        m[:, :3, 3] = -(rt @ t[:, :, None])[:, :, 0]
    else:
        m[:, :3, :3] = r
        m[:, :3, 3] = t
    return m


def project(depth, k, m):
    b, _, h, w = depth.shape
    v, u = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32), indexing="ij")
    pix = torch.stack([u, v, torch.ones_like(u)], 0).view(1, 3, -1)
    pts = (torch.inverse(k) @ pix) * depth.view(b, 1, -1)
    ps = m[:, :3, :3] @ pts + m[:, :3, 3:]
    cam = k @ ps
    z = ps[:, 2:3]
    px, py = cam[:, 0:1] / (z + 1e-7), cam[:, 1:2] / (z + 1e-7)
    grid = torch.cat([px / (w - 1) * 2 - 1, py / (h - 1) * 2 - 1], 1).view(b, 2, h, w).permute(0, 2, 3, 1)
    return grid, z.view(b, 1, h, w)


def volume_depth(sigma_s, z, k, m, ray):
    b, kp, h, w = sigma_s.shape
    v, u = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32), indexing="ij")
    pix = torch.stack([u, v, torch.ones_like(u)], 0).view(1, 3, -1)
    rays = torch.inverse(k) @ pix
    pts = (rays[:, :, None, :] * z[:, None, :, None]).reshape(b, 3, -1)
    ps = m[:, :3, :3] @ pts + m[:, :3, 3:]
    zs = ps[:, 2].clamp_min(1e-3)
    cam = k @ ps
    px, py = cam[:, 0] / zs, cam[:, 1] / zs
    inv_planes = z.reciprocal().flip(1).contiguous()
    inv = zs.reciprocal().contiguous()
    hi = torch.searchsorted(inv_planes, inv).clamp(1, kp - 1)
    lo = hi - 1
    a_lo, a_hi = inv_planes.gather(1, lo), inv_planes.gather(1, hi)
    idx = (kp - 1) - (lo.float() + (inv - a_lo) / (a_hi - a_lo))
    grid = torch.stack([px / (w - 1) * 2 - 1, py / (h - 1) * 2 - 1, idx / (kp - 1) * 2 - 1], -1).view(b, kp, h, w, 3)
    s = F.grid_sample(sigma_s[:, None], grid, align_corners=True)[:, 0]
    d, _ = render(s, z, ray)
    return d


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=5)
    p.add_argument("--height", type=int, default=192)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--batch", type=int, default=4)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(1)
    H, W, B, K = a.height, a.width, a.batch, 24
    enc, dec = Trunk(18, 3), Decoder([64, 64, 128, 256, 512], K)
    penc, pdec = Trunk(18, 6), PoseDecoder(512)
    params = [q for mod in (enc, dec, penc, pdec) for q in mod.parameters()]
    adam = torch.optim.Adam(params, 1e-4)
    colour = torch.rand(B, 3, 3, H, W)
    k0 = torch.tensor([[0.58 * W, 0, 0.5 * W - 0.5], [0, 1.92 * H, 0.5 * H - 0.5], [0, 0, 1.0]])[None].repeat(B, 1, 1)
    rays = []
    for s in range(4):
        f = 1 / 2 ** s
        h, w = H >> s, W >> s
        fx, fy, cx, cy = k0[0, 0, 0] * f, k0[0, 1, 1] * f, (k0[0, 0, 2] + 0.5) * f - 0.5, (k0[0, 1, 2] + 0.5) * f - 0.5
        v, u = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32), indexing="ij")
        rays.append(torch.sqrt(((u - cx) / fx) ** 2 + ((v - cy) / fy) ** 2 + 1)[None, None])

    def depth_of(img, z, q):
        sig = dec(enc(img), q)
        return [sig[s] for s in range(4)], [render(sig[s], z, rays[s])[0] for s in range(4)]

    def step(seed):
        g = torch.Generator().manual_seed(seed)
        lo, hi = 1 / 100.0, 1 / 0.1
        width = (hi - lo) / K
        disp = hi - (torch.arange(K)[None] + torch.rand(B, K, generator=g)) * width
        z = 1 / disp
        q = (disp - lo) / (hi - lo)
        tgt, prev, nxt = colour[:, 0], colour[:, 1], colour[:, 2]
        sig_t, d_t = depth_of(tgt, z, q)
        with torch.no_grad():
            sig_s, d_s = depth_of(torch.cat([prev, nxt]), z.repeat(2, 1), q.repeat(2, 1))
        out = pdec(penc(torch.cat([torch.cat([prev, tgt], 1), torch.cat([tgt, nxt], 1)]))[-1])
        aa, tr, ra, rb = out[:, :3], out[:, 3:6], torch.exp(out[:, 6]), out[:, 7]
        m = [transform(aa[:B], tr[:B], True), transform(aa[B:], tr[B:], False)]
        ab = [(ra[:B], rb[:B]), (ra[B:], rb[B:])]
        srcs = [prev, nxt]
        ident = [pe(s, tgt) + 1e-5 for s in srcs]
        total = 0
        for s in range(4):
            full = F.interpolate(d_t[s], size=(H, W), mode="bilinear", align_corners=False)
            errs = []
            for j in range(2):
                grid, zt = project(full, k0, m[j])
                warped = F.grid_sample(srcs[j], grid, padding_mode="border", align_corners=True)
                a_, b_ = ab[j][0][:, None, None, None], ab[j][1][:, None, None, None]
                warped = (warped - b_) / a_ if j == 0 else warped * a_ + b_
                e = pe(warped, tgt)
                zs_full = F.interpolate(d_s[0][j * B:(j + 1) * B], size=(H, W), mode="bilinear", align_corners=False)
                zs = F.grid_sample(zs_full, grid, mode="nearest", padding_mode="border", align_corners=True)
                keep = ((zt.detach() - zs).abs() / (zt.detach() + zs + 1e-7)) < 0.1
                errs.append(torch.where(keep, e, torch.ones_like(e)))
            lp = torch.cat(ident + errs, 1).min(1)[0].mean()
            disp_s = 1 / d_t[s]
            dn = disp_s / (disp_s.mean((2, 3), True) + 1e-7)
            img = tgt if s == 0 else F.avg_pool2d(tgt, 2 ** s)
            ls = ((dn[..., :-1] - dn[..., 1:]).abs() * torch.exp(-(img[..., :-1] - img[..., 1:]).abs().mean(1, True))).mean() + \
                 ((dn[..., :-1, :] - dn[..., 1:, :]).abs() * torch.exp(-(img[..., :-1, :] - img[..., 1:, :]).abs().mean(1, True))).mean()
            f = 1 / 2 ** s
            ks = k0.clone()
            ks[:, 0, 0] *= f
            ks[:, 1, 1] *= f
            ks[:, 0, 2] = (ks[:, 0, 2] + 0.5) * f - 0.5
            ks[:, 1, 2] = (ks[:, 1, 2] + 0.5) * f - 0.5
            ld = 0
            for j in range(2):
                zst = volume_depth(sig_s[s][j * B:(j + 1) * B], z, ks, m[j].detach(), rays[s])
                ld = ld + ((zst - d_t[s]).abs() / (zst + d_t[s] + 1e-7)).mean()
            total = total + (lp + 1e-3 / 2 ** s * ls + 1e-3 * ld / 2) / 4
        lr = (((ra - 1) ** 2 + rb ** 2).mean())
        total = total + 1e-2 * lr
        adam.zero_grad()
        total.backward()
        adam.step()

    ms = []
    for i in range(a.steps + 1):
        t0 = time.perf_counter()
        step(i)
        if i > 0:
            ms.append((time.perf_counter() - t0) * 1e3)
    ms.sort()
    med = ms[len(ms) // 2]
    print(json.dumps({"impl": "PyTorch eager %s" % torch.__version__, "height": H, "width": W, "batch": B,
                      "threads": a.threads, "step_ms": round(med, 1), "samples_per_s": round(B * 1000 / med, 3)}))


if __name__ == "__main__":
    main()
