#!/usr/bin/python3
"""Issue 21's second "done when", reproducibly from a seed: a simulated LCD session from a camera
whose polariser axes, crosstalk and screen response differ from the synthetic training data,
then fine-tuning the default model on it and measuring the held-out poses before and after.

  1. polar-fake-camera --scene lcd (polariser offsets, crosstalk, screen gamma, noise) and polard,
     in a private network namespace (as training/tests/test_lcd_chain.py does: unshare(CLONE_NEWNET)
     with lo up, so the camera's 127.0.0.1:3956 is this run's alone);
  2. python3 -m training lcd-acquire (N poses, roll over 0..180, tilt <= 20 deg);
  3. python3 -m training lcd-truth (every 4th pose held out);
  4. python3 -m training finetune with the recipe (defaults: the one bench/lcd/README.md chose);
  5. python3 -m training lcd-evaluate on the held-out poses, the default model vs the fine-tuned one;
  6. optionally (--synthetic-check N) S0 PSNR / AoLP MAE of both models on N synthetic tiles of the
     *training* split (seed stream 'train', a seed no training run uses) -- the "not worse" check
     used for recipe selection; it never reads training/evaluate's evaluation set.

Prints the figures (AoLP MAE before/after, change %, S0 PSNR before/after) and every command it ran;
writes OUT/summary.json. Run as root (the network namespace) with Debian's /usr/bin/python3:

  bench/lcd/lcd_finetune_experiment.py --seed 101 --out /tmp/lcd-ft-101
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))
BUILD = Path(os.environ.get("POLAR_BUILD_DIR", REPO / "build")).resolve()
FAKE_CAMERA = BUILD / "tests/polar-fake-camera"
POLARD = BUILD / "daemon/polard"
POLARCTL = BUILD / "client/polarctl"
PYTHON = "/usr/bin/python3"
DEFAULT_MODEL = REPO / "models/pfadn-default.pfadn"
SYNTHETIC_CHECK_SEED = 7919  # seed stream 'train' with this seed: no training run here uses it

COMMANDS = []


def log_command(argv, note=""):
    text = " ".join(shlex.quote(str(a)) for a in argv)
    COMMANDS.append(text)
    print("$ " + text + (("   # " + note) if note else ""), flush=True)


def run(argv, timeout, nice=False):
    argv = [str(a) for a in argv]
    if nice:
        argv = ["nice", "-n", "5"] + argv
    log_command(argv)
    t0 = time.monotonic()
    env = dict(os.environ, POLAR_BUILD_DIR=str(BUILD))
    r = subprocess.run(argv, cwd=str(REPO), capture_output=True, text=True, timeout=timeout, env=env)
    dt = time.monotonic() - t0
    if r.returncode != 0:
        sys.exit("failed (%d) after %.0f s: %s\n%s%s" % (r.returncode, dt, argv[0], r.stdout[-4000:], r.stderr[-4000:]))
    return r, dt


def private_network():
    import ctypes
    import shutil
    if os.geteuid() != 0 or not shutil.which("ip"):
        sys.exit("needs root and ip(8): the fake camera and polard run in a private network namespace")
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.unshare(0x40000000) != 0:  # CLONE_NEWNET
        sys.exit("unshare(CLONE_NEWNET) failed: errno %d" % ctypes.get_errno())
    if subprocess.run(["ip", "link", "set", "lo", "up"]).returncode != 0:
        sys.exit("ip link set lo up failed in the new network namespace")
    log_command(["unshare", "-n"], "this process and its children: a private network namespace, lo up")


def acquire(a, out):
    from bench_child import Child, start_fake_camera
    screen = out / "screen"
    screen.mkdir(parents=True)
    serial = "LF%d" % (a.seed % 100000)
    physics = {"alpha_deg": a.alpha, "gamma": a.gamma, "black": a.black, "gain": a.gain, "ambient": a.ambient}
    offsets = [float(v) for v in a.offsets.split(",")]
    cam_argv = [FAKE_CAMERA, "--serial", serial, "--fps", "20", "--width", a.width, "--height", a.height,
                "--pixel-format", "Mono12p", "--render-threads", "2", "--scene", "lcd", "--lcd-screen", screen,
                "--noise", "--seed", a.seed, "--polariser-offsets-deg", ",".join(repr(v) for v in offsets),
                "--crosstalk", repr(a.crosstalk), "--lcd-alpha-deg", repr(a.alpha), "--lcd-gamma", repr(a.gamma),
                "--lcd-black", repr(a.black), "--lcd-gain", repr(a.gain), "--lcd-ambient", repr(a.ambient)]
    cam_argv = [str(v) for v in cam_argv]
    procs = []
    try:
        log_command(cam_argv, "background")
        cam, why = start_fake_camera(cam_argv)
        if not cam:
            sys.exit(why)
        procs.append(cam)
        config = out / (serial + ".conf")
        config.write_text("[camera]\nserial = %s\nlost_after_s = 2\n[demosaic]\nmethod = bilinear\nthreads = 1\n"
                          "[publish]\nendpoint = tcp://127.0.0.1:*\n[control]\nendpoint = tcp://127.0.0.1:*\n" % serial)
        d_argv = [str(POLARD), "--config", str(config)]
        log_command(d_argv, "background")
        daemon = Child(d_argv)
        procs.append(daemon)
        m = daemon.wait_for(r"control on ([^\s,]+)", 30)
        if not m or not daemon.wait_for("streaming", 30):
            sys.exit("polard did not start streaming:\n" + daemon.output())
        settings = dict(physics, polariser_offsets_deg=offsets, crosstalk=a.crosstalk, noise=True, seed=a.seed)
        _, dt = run([PYTHON, "-m", "training", "lcd-acquire", out / "session", "--endpoint", m.group(1),
                     "--polarctl", POLARCTL, "--no-prompt", "--poses", a.poses, "--simulate-screen", screen,
                     "--sim-seed", a.seed, "--sim-max-tilt", a.max_tilt, "--seed", a.seed,
                     "--sim-settings", json.dumps(settings)], timeout=1800)
    finally:
        for p in reversed(procs):
            p.close()
    return dt


def synthetic_check(models, count, seed, tile=256):
    """S0 PSNR / AoLP MAE (DoLP >= 0.05) of each model over `count` synthetic samples of the training
    split (seed stream 'train', `seed`): a development check that never touches the evaluation set."""
    import numpy as np
    from training import metrics, synthetic
    samples = [synthetic.make_sample("train", seed, i, (tile, tile)) for i in range(count)]
    res = {}
    for name, path in models.items():
        qs = []
        for s in samples:
            p = _demosaic_file(path, s.mosaic)
            qs.append(metrics.measure(p["s0"], p["aolp"], p["dolp"], s.s0, s.aolp, s.dolp))
        res[name] = {"s0_psnr_db": float(np.mean([q.s0_psnr_db for q in qs])),
                     "aolp_mae_deg": float(np.mean([q.aolp_mae_deg_masked for q in qs]))}
    return res


_NETS = {}


def _demosaic_file(path, mosaic):
    import torch
    from training import pfadn_torch, trainer
    if path not in _NETS:
        net, conv, _ = trainer.initial_network(trainer.Recipe(init=str(path)))
        net.eval()
        _NETS[path] = (net, trainer.model_meta(conv), tuple(conv["mosaic_phase"]))
    net, meta, phase = _NETS[path]
    with torch.no_grad():
        return pfadn_torch.demosaic(net, meta, mosaic, phase=phase)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, required=True, help="seeds the pose plan, the shown images and the noise")
    ap.add_argument("--out", required=True, help="directory to create (session, pairs, run, reports)")
    ap.add_argument("--poses", type=int, default=32)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--max-tilt", type=float, default=20.0)
    ap.add_argument("--offsets", default="2,-2,2,-2",
                    help="polariser offsets of the 0/45/90/135 filters, deg (README: offsets with d0 = -d90 and "
                         "d45 = -d135 only scale S1/S2 and leave the AoLP nearly unbiased)")
    ap.add_argument("--crosstalk", type=float, default=0.05)
    ap.add_argument("--gamma", type=float, default=1.8, help="screen response p^G (the fake camera's default is 2.2)")
    ap.add_argument("--alpha", type=float, default=30.0)
    ap.add_argument("--black", type=float, default=0.02)
    ap.add_argument("--gain", type=float, default=0.8)
    ap.add_argument("--ambient", type=float, default=0.05)
    # the recipe (defaults: bench/lcd/README.md's choice)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--lr-final", type=float, default=1e-5)
    ap.add_argument("--val-fraction", type=float, default=0.1)
    ap.add_argument("--train-only", default="angle", choices=("", "angle"), help="'' = every weight")
    ap.add_argument("--synthetic-mix", type=float, default=0.5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--synthetic-check", type=int, default=0,
                    help="also measure both models on this many synthetic training-split tiles (dev check)")
    ap.add_argument("--reuse", help="an earlier OUT whose session/ and pairs/ to reuse (a second recipe)")
    a = ap.parse_args()
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=False)
    for b in (FAKE_CAMERA, POLARD, POLARCTL):
        if not b.is_file():
            sys.exit("%s is not built (POLAR_BUILD_DIR=%s)" % (b, BUILD))
    times = {}
    if a.reuse:
        pairs = Path(a.reuse).resolve() / "pairs"
        if not (pairs / "report.json").is_file():
            sys.exit("--reuse %s: no pairs/report.json there" % a.reuse)
    else:
        private_network()
        times["acquire_s"] = acquire(a, out)
        pairs = out / "pairs"
        _, times["truth_s"] = run([PYTHON, "-m", "training", "lcd-truth", out / "session", "-o", pairs,
                                   "--no-pictures"], timeout=1800)
    ft = out / "run"
    argv = [PYTHON, "-m", "training", "finetune", ft, "--init", DEFAULT_MODEL, "--recorded", pairs / "train",
            "--val-fraction", a.val_fraction, "--steps", a.steps, "--lr", a.lr, "--lr-final", a.lr_final,
            "--threads", a.threads, "--seed", 0, "--validate-every", a.steps, "--log-every", 50,
            "--camera-serial", "LF%d" % (a.seed % 100000)]
    if a.train_only:
        argv += ["--train-only", a.train_only]
    if a.synthetic_mix:
        argv += ["--synthetic-mix", a.synthetic_mix]
    _, times["finetune_s"] = run(argv, timeout=7200, nice=True)
    report = out / "lcd-evaluate.md"
    _, times["evaluate_s"] = run([PYTHON, "-m", "training", "lcd-evaluate", pairs / "held-out", "--model",
                                  "before=%s" % DEFAULT_MODEL, "--model", "after=%s" % (ft / "model.pfadn"),
                                  "--output", report], timeout=1800)
    figures = parse_report(report.read_text())
    summary = {"seed": a.seed, "args": vars(a), "figures": figures, "times_s": times, "commands": COMMANDS,
               "report": str(report), "model": str(ft / "model.pfadn")}
    if a.synthetic_check:
        t0 = time.monotonic()
        summary["synthetic_check"] = synthetic_check({"before": DEFAULT_MODEL, "after": ft / "model.pfadn"},
                                                     a.synthetic_check, SYNTHETIC_CHECK_SEED)
        times["synthetic_check_s"] = time.monotonic() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    b, f = figures["before"], figures["after"]
    print("\nheld-out poses of %s (%d frames):" % (pairs / "held-out", figures["frames"]))
    print("  AoLP MAE (DoLP >= 0.05): before %.3f deg, after %.3f deg, change %+.1f%%"
          % (b["aolp_mae_deg"], f["aolp_mae_deg"], 100 * (f["aolp_mae_deg"] / b["aolp_mae_deg"] - 1)))
    print("  S0 PSNR: before %.2f dB, after %.2f dB (%+.2f dB)"
          % (b["s0_psnr_db"], f["s0_psnr_db"], f["s0_psnr_db"] - b["s0_psnr_db"]))
    if "synthetic_check" in summary:
        sc = summary["synthetic_check"]
        print("synthetic training-split check (%d tiles, seed %d): S0 PSNR %.2f -> %.2f dB (%+.3f), AoLP MAE %.3f -> "
              "%.3f deg (%+.3f)" % (a.synthetic_check, SYNTHETIC_CHECK_SEED, sc["before"]["s0_psnr_db"],
                                    sc["after"]["s0_psnr_db"], sc["after"]["s0_psnr_db"] - sc["before"]["s0_psnr_db"],
                                    sc["before"]["aolp_mae_deg"], sc["after"]["aolp_mae_deg"],
                                    sc["after"]["aolp_mae_deg"] - sc["before"]["aolp_mae_deg"]))
    print("times: " + ", ".join("%s %.0f s" % kv for kv in times.items()))
    print("commands:\n  " + "\n  ".join(COMMANDS))


def parse_report(text):
    """The before/after rows of lcd-evaluate's table: S0 PSNR and AoLP MAE (DoLP >= 0.05) means."""
    rows, frames = {}, 0
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 4 and cells[0] in ("before", "after") and "±" in cells[1]:
            rows[cells[0]] = {"s0_psnr_db": float(cells[1].split("±")[0]),
                              "aolp_mae_deg": float(cells[3].split("±")[0])}
        if line.endswith("frames of") or " frames of `" in line:
            frames = int(line.split()[0])
    if set(rows) != {"before", "after"}:
        sys.exit("could not read the before/after rows of lcd-evaluate's report")
    rows["frames"] = frames
    return rows


if __name__ == "__main__":
    main()
