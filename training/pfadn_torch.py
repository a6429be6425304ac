"""The PFADN network in PyTorch with exactly the polard engine's semantics.

Every rule below is the one daemon/demosaic/pfadn/ implements (tile_forward.h; the layers
in daemon/kernels/pfadn_layers.h), which in turn reproduces the authors' Keras network;
tests/test_engine_agreement.py checks the two against each other through `polarctl demosaic`.

  - Mosaiced-conv block: for each parity (r, c) a 2x2 stride-2 conv of the input cropped
    by r rows and c columns, i.e. anchored at the pixel with that parity; the last image
    row/column (odd parity) has no 2x2 window of its own and repeats the same-parity
    pixel two rows/columns back (the Keras block duplicates the second-to-last row/column),
    which on the per-parity cell grid is a one-cell replicate pad; then ReLU.
  - Parity stacking into the 64-channel cube in the order (row 0, col 0), (row 1, col 0),
    (row 0, col 1), (row 1, col 1): t[::2, ::2], t[1::2, ::2], t[::2, 1::2], t[1::2, 1::2].
  - 1x1 / 3x3 / 5x5 convolutions with zero 'same' padding, ReLU except the transposed conv
    and the two heads.
  - Transposed conv 5x5 stride 2, TensorFlow 'same': kernel unflipped, full output of
    2n + 3, one cropped before and two after.
  - Bilinear x2 with half-pixel centres, neighbour clamped at the border (Keras
    UpSampling2D(interpolation='bilinear') == torch align_corners=False).
  - (u, v) normalised with epsilon 1e-12 on the squared norm.
Units (model_file.ModelFile): network input = input_scale * normalised mosaic; S0 =
max(raw * intensity_to_s0, 0); AoLP = aolp_sign * 0.5 * atan2(v, u) in [-pi/2, pi/2).
"""
import math

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from . import network_spec
from .network_spec import FEATURE_CHANNELS, CUBE_CHANNELS, LAYERS


class MosaicConvBlock(nn.Module):
    """Four 2x2 stride-2 convs, one per pixel parity, with the engine's border rule."""

    def __init__(self, in_channels, out_channels):
        super().__init__()
        # index 2 * r + c: the conv whose output lands on row parity r, column parity c
        self.convs = nn.ModuleList(nn.Conv2d(in_channels, out_channels, 2, stride=2) for _ in range(4))

    def parity_cells(self, x):
        """Per parity (r, c), the block's output at the pixels of that parity as a cell grid."""
        cells = {}
        for r in (0, 1):
            for c in (0, 1):
                y = self.convs[2 * r + c](x[:, :, r:, c:])
                if r or c:  # the last odd row/column repeats the one two pixels back
                    y = F.pad(y, (0, c, 0, r), mode="replicate")
                cells[(r, c)] = F.relu(y)
        return cells

    @staticmethod
    def interleave(cells):
        c00, c01, c10, c11 = cells[(0, 0)], cells[(0, 1)], cells[(1, 0)], cells[(1, 1)]
        b, ch, n, m = c00.shape
        top = torch.stack((c00, c01), dim=-1)  # (b, ch, n, m, 2)
        bottom = torch.stack((c10, c11), dim=-1)
        return torch.stack((top, bottom), dim=3).reshape(b, ch, 2 * n, 2 * m)

    def forward(self, x):
        return self.interleave(self.parity_cells(x))


def _subpixel_index():
    """Gather index that turns the 5x5 stride-2 transposed-conv kernel into four 3x3
    kernels, one per output pixel parity (py, px), over the input cells m-1, m, m+1: output
    2m+p, tap j (input cell m+j-1) uses 5x5 index 3 - 2j + p; index 25 is a zero."""
    taps = {0: (3, 1, None), 1: (4, 2, 0)}
    idx = torch.full((4, 3, 3), 25, dtype=torch.long)
    for py in (0, 1):
        for px in (0, 1):
            for jy, ky in enumerate(taps[py]):
                for jx, kx in enumerate(taps[px]):
                    if ky is not None and kx is not None:
                        idx[2 * py + px, jy, jx] = 5 * ky + kx
    return idx


_SUBPIXEL_INDEX = _subpixel_index()


def transposed_conv_same(x, weight, bias):
    """TensorFlow's 5x5 stride-2 'same' transposed conv to one channel: full(2i + k) +=
    in(i) * w[k] (unflipped), out(o) = full(o + 1) + bias, computed as four 3x3 convs (one
    per output parity) and a pixel shuffle, which is exact and much faster on the CPU than
    ConvTranspose2d. weight: ConvTranspose2d layout (in, 1, 5, 5)."""
    cin = weight.shape[0]
    flat = torch.cat((weight.reshape(cin, 25), weight.new_zeros(cin, 1)), dim=1)  # (in, 26)
    k = flat[:, _SUBPIXEL_INDEX.reshape(-1)].reshape(cin, 4, 3, 3).permute(1, 0, 2, 3)
    y = F.conv2d(x, k.contiguous(), bias.expand(4), padding=1)
    return F.pixel_shuffle(y, 2)


class PFADN(nn.Module):
    """Raw network: mosaic (B, 1, H, W), H and W even -> intensity (B, 1, H, W), uv (B, 2, H, W)."""

    def __init__(self):
        super().__init__()
        F_ = FEATURE_CHANNELS
        self.block0 = MosaicConvBlock(1, F_)
        self.block1 = MosaicConvBlock(F_, F_)
        self.int_shrink = nn.Conv2d(CUBE_CHANNELS, 12, 1)
        self.int_map = nn.ModuleList(nn.Conv2d(12, 12, 3, padding=1) for _ in range(4))
        self.int_expand = nn.Conv2d(12, CUBE_CHANNELS, 1)
        self.int_deconv = nn.ConvTranspose2d(CUBE_CHANNELS, 1, 5, stride=2, padding=1)
        self.ang_reduce = nn.Conv2d(CUBE_CHANNELS, 12, 1)
        self.ang_conv1 = nn.Conv2d(12, 12, 3, padding=1)
        self.ang_conv2 = nn.Conv2d(12, 8, 3, padding=1)
        self.head_u = nn.Conv2d(8, 1, 5, padding=2)
        self.head_v = nn.Conv2d(8, 1, 5, padding=2)

    def layer_modules(self):
        """Module of each network_spec layer name."""
        m = {}
        for block, mod in ((0, self.block0), (1, self.block1)):
            for r in (0, 1):
                for c in (0, 1):
                    m[network_spec.mosaic_layer_name(block, r, c)] = mod.convs[2 * r + c]
        m["int.shrink"] = self.int_shrink
        for i in range(4):
            m["int.map%d" % (i + 1)] = self.int_map[i]
        m["int.expand"] = self.int_expand
        m["int.deconv"] = self.int_deconv
        m["ang.reduce"] = self.ang_reduce
        m["ang.conv1"] = self.ang_conv1
        m["ang.conv2"] = self.ang_conv2
        m["ang.head_u"] = self.head_u
        m["ang.head_v"] = self.head_v
        return m

    def forward(self, mosaic):
        h, w = mosaic.shape[-2:]
        if h % 2 or w % 2 or h < 4 or w < 4:
            raise ValueError("PFADN needs an even-sized mosaic of at least 4x4, got %dx%d" % (w, h))
        t = self.block0(mosaic)
        cells = self.block1.parity_cells(t)
        cube = torch.cat((cells[(0, 0)], cells[(1, 0)], cells[(0, 1)], cells[(1, 1)]), dim=1)

        x = F.relu(self.int_shrink(cube))
        for conv in self.int_map:
            x = F.relu(conv(x))
        x = F.relu(self.int_expand(x))
        intensity = transposed_conv_same(x, self.int_deconv.weight, self.int_deconv.bias)

        a = F.relu(self.ang_reduce(cube))
        a = F.relu(self.ang_conv1(a))
        a = F.relu(self.ang_conv2(a))
        a = F.interpolate(a, scale_factor=2, mode="bilinear", align_corners=False)
        # the two 5x5 heads as one conv with two output channels (u, v)
        uv = F.conv2d(a, torch.cat((self.head_u.weight, self.head_v.weight)),
                      torch.cat((self.head_u.bias, self.head_v.bias)), padding=2)
        norm = torch.sqrt(torch.clamp((uv * uv).sum(dim=1, keepdim=True), min=1e-12))
        return intensity, uv / norm


# ---------------------------------------------------------------------------------------
# Weights <-> model file tensors (Keras layouts)

def load_weights(net, model):
    """Copies the tensors of a model_file.ModelFile into `net`."""
    model.validate()
    mods = net.layer_modules()
    with torch.no_grad():
        for spec in LAYERS:
            k = torch.from_numpy(np.asarray(model.tensors[spec.kernel_name], dtype=np.float32))
            # conv [kh, kw, in, out] -> [out, in, kh, kw]; deconv [kh, kw, out, in] -> [in, out, kh, kw]
            mods[spec.name].weight.copy_(k.permute(3, 2, 0, 1))
            mods[spec.name].bias.copy_(torch.from_numpy(np.asarray(model.tensors[spec.bias_name], dtype=np.float32)))
    return net


def export_tensors(net):
    """The network's weights as model-file tensors (name -> float32 ndarray, Keras layout)."""
    mods = net.layer_modules()
    out = {}
    with torch.no_grad():
        for spec in LAYERS:
            w = mods[spec.name].weight.detach().cpu().float()
            out[spec.kernel_name] = np.ascontiguousarray(w.permute(2, 3, 1, 0).numpy())
            out[spec.bias_name] = np.ascontiguousarray(mods[spec.name].bias.detach().cpu().float().numpy())
    return out


def random_network(seed):
    """A network with seeded random weights in which every ReLU stays partly active."""
    g = torch.Generator().manual_seed(seed)
    net = PFADN()
    with torch.no_grad():
        for spec in LAYERS:
            mod = net.layer_modules()[spec.name]
            fan_in = spec.kernel * spec.kernel * spec.in_channels
            if spec.kind == "deconv":
                fan_in = spec.in_channels * 6  # about 6 of the 25 taps reach each output pixel
            mod.weight.copy_(torch.randn(mod.weight.shape, generator=g) * math.sqrt(2.0 / fan_in))
            mod.bias.copy_(torch.rand(mod.bias.shape, generator=g) * 0.1 - 0.02)
    return net


# ---------------------------------------------------------------------------------------
# Whole-frame inference in physical units, as the engine delivers it

def _pad_to_phase(mosaic, pad_x, pad_y):
    """The engine's reflect-101 one-pixel pad that brings a frame into the model's phase."""
    return np.pad(mosaic, ((1 if pad_y else 0,) * 2, (1 if pad_x else 0,) * 2), mode="reflect")


def authors_dolp(mosaic, model_phase):
    """DoLP as the authors (and the engine) compute it: quarter-resolution Stokes of the
    mosaic (least-squares S0), OpenCV INTER_CUBIC x2, clamped to [0, 1]."""
    dx, dy = model_phase
    quarter = {}
    for y in (0, 1):
        for x in (0, 1):
            angle = {(0, 0): 90, (1, 0): 45, (0, 1): 135, (1, 1): 0}[((x + dx) & 1, (y + dy) & 1)]
            quarter[angle] = mosaic[y::2, x::2].astype(np.float32)
    s0 = 0.5 * (quarter[0] + quarter[45] + quarter[90] + quarter[135])
    s1 = quarter[0] - quarter[90]
    s2 = quarter[45] - quarter[135]
    q = np.where(s0 > 0, np.sqrt(s1 * s1 + s2 * s2) / np.where(s0 > 0, s0, 1), 0).astype(np.float32)
    h, w = mosaic.shape
    return np.clip(cv2.resize(q, (w, h), interpolation=cv2.INTER_CUBIC), 0.0, 1.0)


def wrap_aolp(a):
    """Wraps angles into [-pi/2, pi/2)."""
    return np.where(a >= np.pi / 2, a - np.pi, np.where(a < -np.pi / 2, a + np.pi, a))


def demosaic(net, model, mosaic, phase=(0, 0)):
    """Runs the network on a whole normalised mosaic (H x W float array in `phase`) and
    returns the engine's planes: dict of s0, s1, s2, aolp, dolp, raw_intensity, u, v."""
    mosaic = np.asarray(mosaic, dtype=np.float32)
    pad_x = (phase[0] ^ model.mosaic_phase[0]) != 0
    pad_y = (phase[1] ^ model.mosaic_phase[1]) != 0
    net_in = _pad_to_phase(mosaic, pad_x, pad_y) if (pad_x or pad_y) else mosaic
    with torch.no_grad():
        x = torch.from_numpy(np.ascontiguousarray(net_in))[None, None] * float(model.input_scale)
        intensity, uv = net(x)
    oy, ox = int(pad_y), int(pad_x)
    h, w = mosaic.shape
    raw = intensity[0, 0].numpy()[oy:oy + h, ox:ox + w]
    u = uv[0, 0].numpy()[oy:oy + h, ox:ox + w]
    v = uv[0, 1].numpy()[oy:oy + h, ox:ox + w]
    dolp = authors_dolp(net_in, model.mosaic_phase)[oy:oy + h, ox:ox + w]
    s0 = np.maximum(raw * np.float32(model.intensity_to_s0()), 0).astype(np.float32)
    sign = float(model.aolp_sign)
    aolp = wrap_aolp(sign * 0.5 * np.arctan2(v, u)).astype(np.float32)
    return {"s0": s0, "s1": s0 * dolp * u, "s2": s0 * dolp * sign * v, "aolp": aolp, "dolp": dolp,
            "raw_intensity": raw, "u": u, "v": v}
