#!/usr/bin/python3
"""PyTorch timing of the PFADN network for the side-by-side figures of polar-pfadn-bench.

The network is the one of training/pfadn_torch.py (the engine's semantics, borders
included; its tests hold it to the engine), with the weights of a polard model file read
by training/model_file.py: this script adds only the timing.

Called by bench/pfadn/torch_baseline.cpp as a subprocess with a folder holding
model.pfadn (the bench's model, proto/polar/v1/model.proto) and mosaic.bin (height x
width float32, fed to the network as is, like the engine's raw outputs the bench compares
with). Prints progress lines, "cpu_ms_per_frame=<median>" (process CPU time, for the bench
to compare with the engine) and "ms_per_frame=<median>" (wall clock), and writes
intensity.bin, u.bin, v.bin (raw intensity and the normalised (u, v)).
"""
import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from training import model_file, pfadn_torch  # noqa: E402  (the repository root is on the path now)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--runs", type=int, default=1)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    model = model_file.load_model_file(os.path.join(a.dir, "model.pfadn"))
    net = pfadn_torch.load_weights(pfadn_torch.PFADN(), model).eval()
    mosaic = np.fromfile(os.path.join(a.dir, "mosaic.bin"), dtype=np.float32).reshape(1, 1, a.height, a.width)
    x = torch.from_numpy(mosaic)
    times, cpu = [], []
    with torch.no_grad():
        for _ in range(a.runs):
            t0, c0 = time.perf_counter(), time.process_time()
            intensity, uv = net(x)
            times.append(1e3 * (time.perf_counter() - t0))
            cpu.append(1e3 * (time.process_time() - c0))
    print("torch %s, %d thread(s): %s ms" % (torch.__version__, a.threads, ", ".join("%.0f" % t for t in times)))
    for name, t in (("intensity", intensity[:, 0]), ("u", uv[:, 0]), ("v", uv[:, 1])):
        t.numpy().astype(np.float32).tofile(os.path.join(a.dir, name + ".bin"))
    print("cpu_ms_per_frame=%.3f" % sorted(cpu)[len(cpu) // 2])
    print("ms_per_frame=%.3f" % sorted(times)[len(times) // 2])


if __name__ == "__main__":
    main()
