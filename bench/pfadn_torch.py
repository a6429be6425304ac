#!/usr/bin/python3
"""The PFADN network in PyTorch, for the side-by-side timing of polar-pfadn-bench.

Called by bench/pfadn_bench.cpp as a subprocess with a folder holding weights.bin (the
model's tensors in Keras layout: "PFWT", count, then per tensor: name length, name,
rank, dims, float32 data) and mosaic.bin (height x width float32). Prints progress
lines and "ms_per_frame=<median>" and writes intensity.bin, u.bin, v.bin (raw
intensity and the normalised (u, v)); "cpu_ms_per_frame=" is the process CPU time for the bench to compare with the engine.

The graph follows the authors' Keras semantics: each mosaiced conv crops r rows and c
columns, convolves 2x2 stride 2, lands on its parity pixels (the last row/column of the
odd parity repeats the one two back), ReLU; the cube stacks t[::2,::2], t[1::2,::2],
t[::2,1::2], t[1::2,1::2]; 'same' zero padding; the 5x5 stride-2 transposed conv keeps
outputs [1, 1 + 2n) of its 2n + 3 (TensorFlow 'same'), kernel not flipped; bilinear x2
with half-pixel centres; the heads are l2-normalised.
"""
import argparse
import os
import struct
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F


def read_weights(path):
    with open(path, "rb") as f:
        data = f.read()
    magic, count = struct.unpack_from("<II", data, 0)
    if magic != 0x54574650:
        sys.exit("weights.bin: bad magic")
    off = 8
    tensors = {}
    for _ in range(count):
        (length,) = struct.unpack_from("<I", data, off)
        off += 4
        name = data[off:off + length].decode()
        off += length
        (rank,) = struct.unpack_from("<I", data, off)
        off += 4
        dims = struct.unpack_from("<%di" % rank, data, off)
        off += 4 * rank
        n = int(np.prod(dims))
        tensors[name] = np.frombuffer(data, dtype=np.float32, count=n, offset=off).reshape(dims).copy()
        off += 4 * n
    return tensors


class Pfadn:
    def __init__(self, t):
        def conv(name):  # Keras HWIO -> torch OIHW
            return (torch.from_numpy(t[name + ".kernel"]).permute(3, 2, 0, 1).contiguous(),
                    torch.from_numpy(t[name + ".bias"]))

        self.mconv = [[conv("mconv%d.r%dc%d" % (b, p >> 1, p & 1)) for p in range(4)] for b in range(2)]
        self.int_layers = [conv(n) for n in ("int.shrink", "int.map1", "int.map2", "int.map3", "int.map4",
                                             "int.expand")]
        # Keras [kh, kw, out, in] -> torch conv_transpose weight [in, out, kh, kw].
        self.deconv = (torch.from_numpy(t["int.deconv.kernel"]).permute(3, 2, 0, 1).contiguous(),
                       torch.from_numpy(t["int.deconv.bias"]))
        self.ang_layers = [conv(n) for n in ("ang.reduce", "ang.conv1", "ang.conv2")]
        self.head_u = conv("ang.head_u")
        self.head_v = conv("ang.head_v")

    @staticmethod
    def mosaic_block(x, weights):
        n, _, h, w = x.shape
        out = x.new_zeros((n, weights[0][0].shape[0], h, w))
        for p, (k, b) in enumerate(weights):
            r, c = p >> 1, p & 1
            y = F.conv2d(x[:, :, r:, c:], k, b, stride=2)
            out[:, :, r::2, c::2][:, :, :y.shape[2], :y.shape[3]] = y
            # Keras: the missing last cell row/column repeats the one before it.
            if r and y.shape[2] < h // 2:
                out[:, :, h - 1, c::2] = out[:, :, h - 3, c::2]
            if c and y.shape[3] < w // 2:
                out[:, :, r::2, w - 1] = out[:, :, r::2, w - 3]
        return F.relu(out)

    def __call__(self, mosaic):
        x = self.mosaic_block(mosaic, self.mconv[0])
        x = self.mosaic_block(x, self.mconv[1])
        cube = torch.cat([x[:, :, 0::2, 0::2], x[:, :, 1::2, 0::2], x[:, :, 0::2, 1::2], x[:, :, 1::2, 1::2]], 1)
        t = cube
        for k, b in self.int_layers:
            t = F.relu(F.conv2d(t, k, b, padding=k.shape[2] // 2))
        k, b = self.deconv
        full = F.conv_transpose2d(t, k, b, stride=2)  # 2n + 3 outputs per axis
        intensity = full[:, :, 1:1 + 2 * t.shape[2], 1:1 + 2 * t.shape[3]]
        a = cube
        for k, b in self.ang_layers:
            a = F.relu(F.conv2d(a, k, b, padding=k.shape[2] // 2))
        a = F.interpolate(a, scale_factor=2, mode="bilinear", align_corners=False)
        u = F.conv2d(a, self.head_u[0], self.head_u[1], padding=2)
        v = F.conv2d(a, self.head_v[0], self.head_v[1], padding=2)
        norm = torch.rsqrt(torch.clamp(u * u + v * v, min=1e-12))
        return intensity, u * norm, v * norm


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--runs", type=int, default=1)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    net = Pfadn(read_weights(os.path.join(a.dir, "weights.bin")))
    mosaic = np.fromfile(os.path.join(a.dir, "mosaic.bin"), dtype=np.float32).reshape(1, 1, a.height, a.width)
    x = torch.from_numpy(mosaic)
    times, cpu = [], []
    with torch.no_grad():
        for _ in range(a.runs):
            t0, c0 = time.perf_counter(), time.process_time()
            intensity, u, v = net(x)
            times.append(1e3 * (time.perf_counter() - t0))
            cpu.append(1e3 * (time.process_time() - c0))
    print("torch %s, %d thread(s): %s ms" % (torch.__version__, a.threads, ", ".join("%.0f" % t for t in times)))
    for name, t in (("intensity", intensity), ("u", u), ("v", v)):
        t.numpy().astype(np.float32).tofile(os.path.join(a.dir, name + ".bin"))
    print("cpu_ms_per_frame=%.3f" % sorted(cpu)[len(cpu) // 2])
    print("ms_per_frame=%.3f" % sorted(times)[len(times) // 2])


if __name__ == "__main__":
    main()
