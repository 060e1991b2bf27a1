#!/usr/bin/python3
"""Writes a weight folder in the layout of DevNet's released checkpoints, with seeded random
values (the real ones cannot be downloaded here; the layout and the arithmetic are what is
checked), and the PyTorch forward of a real frame through it, for the import test.

The modules are written from ../shared/docs/devnet-spec.md, section 3 (the released
networks_dev/depth_decoder.py as the spec describes it), with the released parameter names:
stage i = 4..0 has reduce<i> (1x1, no bias), iconv<i> (Conv3x3: reflection pad + 3x3, "conv"),
merge<i> (channel attention "ca.fc.0/2" + zero-padded 3x3 "conv_se", ReLU), disp<i>
(Sequential(Conv3x3, ReLU)); densities + 1e-8; channel 0 the far plane. The encoder is
Monodepth2's (torchvision ResNet-18 under "encoder."), as in the released code.

Writes OUT_DIR/{encoder,depth,pose_encoder,pose}.pth (OrderedDicts, as torch.save of the
released code) and OUT_DIR/reference.pt, a dict of tensors: "image" [1,3,H,W] (the frame,
RGB in [0, 1], resized with OpenCV's INTER_AREA), "sigma0".."sigma3" (the densities with
channel k the k-th nearest plane, devo's order) and "depth" (rendered as devo renders:
planes at the K inverse-depth bin centres between 0.1 and 100 m, near to far, intervals
times |K^-1 (u, v, 1)| (in double, then float), the last 1e3, weights normalised; intrinsics 0.58 W, 1.92 H, W/2 - 0.5,
H/2 - 0.5).

usage: make_released_fixture.py OUT_DIR IMAGE [HEIGHT WIDTH PLANES]
"""
import collections
import pathlib
import sys

import cv2
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

from bench_devnet_pytorch import Conv3x3, render  # the same layers and renderer as the bench


class ChannelAttention(nn.Module):
    def __init__(self, c):
        super().__init__()
        h = max(c // 16, 1)
        self.fc = nn.Sequential(nn.Linear(c, h, bias=False), nn.ReLU(), nn.Linear(h, c, bias=False))

    def forward(self, x):
        return x * torch.sigmoid(self.fc(x.mean((2, 3))))[:, :, None, None]


class AttentionModule(nn.Module):
    def __init__(self, c, o):
        super().__init__()
        self.ca = ChannelAttention(c)
        self.conv_se = nn.Conv2d(c, o, 3, padding=1)

    def forward(self, x):
        return F.relu(self.conv_se(self.ca(x)))


class ReleasedDecoder(nn.Module):
    def __init__(self, enc_ch, planes):
        super().__init__()
        self.planes = planes
        for i in range(4, -1, -1):
            red = 512 if i == 4 else 256
            cin = 512 if i == 4 else 256 + 256 + planes
            out = planes if i == 0 else 256
            setattr(self, f"reduce{i}", nn.Conv2d(enc_ch[i], red, 1, bias=False))
            setattr(self, f"iconv{i}", Conv3x3(cin, out))
            setattr(self, f"merge{i}", AttentionModule(out, out))
            setattr(self, f"disp{i}", nn.Sequential(Conv3x3(out, planes), nn.ReLU()))

    def forward(self, f):
        sigma, x, prev = {}, None, None
        for i in range(4, -1, -1):
            y = getattr(self, f"reduce{i}")(f[i])
            if i < 4:
                y = torch.cat([y, 0.5 * x, 0.1 * prev], 1)
            x = F.leaky_relu(getattr(self, f"iconv{i}")(y), 0.01)
            x = F.leaky_relu(getattr(self, f"merge{i}")(x), 0.01)
            x = F.interpolate(x, scale_factor=2, mode="nearest")
            prev = getattr(self, f"disp{i}")(x) + 1e-8
            if i < 4:
                sigma[i] = prev
        return sigma


def encoder_features(net, x):
    x = (x - 0.45) / 0.225
    f = [net.relu(net.bn1(net.conv1(x)))]
    f.append(net.layer1(net.maxpool(f[-1])))
    for layer in (net.layer2, net.layer3, net.layer4):
        f.append(layer(f[-1]))
    return f


def main():
    if len(sys.argv) not in (3, 6):
        sys.exit(__doc__)
    out, image = pathlib.Path(sys.argv[1]), sys.argv[2]
    h, w, k = (int(v) for v in sys.argv[3:6]) if len(sys.argv) == 6 else (64, 128, 8)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    enc = torchvision.models.resnet18(weights=None)
    dec = ReleasedDecoder([64, 64, 128, 256, 512], k)
    with torch.no_grad():  # away from the initialisation: BN statistics, no dead ReLUs
        for m in enc.modules():
            if isinstance(m, nn.BatchNorm2d):
                m.running_mean.uniform_(-0.1, 0.1)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.1, 0.1)
        for p in dec.parameters():
            p.add_(0.02 * torch.randn_like(p))
        for i in range(5):  # densities off ReLU's zero: every ray absorbed, a well-posed depth
            getattr(dec, f"disp{i}")[0].conv.bias.add_(0.05)
    enc.eval()
    dec.eval()
    state = collections.OrderedDict(("encoder." + n, v) for n, v in enc.state_dict().items() if not n.startswith("fc."))
    state["height"], state["width"], state["use_stereo"] = h, w, False
    torch.save(state, out / "encoder.pth")
    torch.save(collections.OrderedDict(dec.state_dict()), out / "depth.pth")
    bgr = cv2.imread(image, cv2.IMREAD_COLOR)
    if bgr is None:
        sys.exit(f"{image}: cannot read")
    rgb = cv2.cvtColor(cv2.resize(bgr, (w, h), interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2RGB)
    x = torch.from_numpy(rgb).permute(2, 0, 1)[None].float() / 255.0
    with torch.no_grad():
        sigma = dec(encoder_features(enc, x))
        near, far = 1 / 0.1, 1 / 100.0
        width = (near - far) / k
        z = 1 / (near - (torch.arange(k, dtype=torch.float32) + 0.5) * width)[None]
        fx, fy, cx, cy = 0.58 * w, 1.92 * h, w / 2 - 0.5, h / 2 - 0.5
        v, u = torch.meshgrid(torch.arange(h, dtype=torch.float64), torch.arange(w, dtype=torch.float64), indexing="ij")
        ray = torch.sqrt(((u - cx) / fx) ** 2 + ((v - cy) / fy) ** 2 + 1).float()[None, None]
        near_first = {s: sigma[s].flip(1) for s in sigma}  # channel 0 far -> devo's near first
        depth, _ = render(near_first[0], z, ray)
    ref = {"image": x.contiguous(), "depth": depth.contiguous()}
    ref.update({f"sigma{s}": near_first[s].contiguous() for s in range(4)})
    torch.save(ref, out / "reference.pt")
    print(f"{out}: released-layout weights (K = {k}, {h}x{w}) and reference.pt; depth "
          f"{float(depth.min()):.3f}..{float(depth.max()):.3f} m")


if __name__ == "__main__":
    main()
