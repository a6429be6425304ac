"""`python3 -m training lcd-evaluate PAIRS/held-out --model before=A.pfadn --model after=B.pfadn`:
the accuracy of PFADN models (and of the classical methods) on LCD training pairs, inside each
pair's mask only, through the product's own code (`polarctl demosaic`, as training/evaluate.py
runs it: engine_cli.demosaic_file).

PAIRS/held-out is the recorded-frame layout `lcd-truth` writes (docs/training.md, "Fine-tuning on
recorded data"; training/recorded.py reads it): pose-NNN/{mosaic.tiff, truth_s0.tiff,
truth_aolp.tiff, truth_dolp.tiff, mask.png, meta.json}. A recording REC.h5 with truth planes (and
truth_mask) is read the same way. A frame without a mask is measured over all its pixels.

Per frame, with the project's definitions (training/metrics.py, daemon/core/quality_metrics.cpp)
restricted to the mask: an 8-pixel border is ignored; S0 PSNR = 10 log10(2^2 / MSE) over the
masked pixels; AoLP MAE in degrees with the 180-degree wrap over the masked pixels whose true
DoLP >= 0.05 (and over all masked pixels); S0 MAE; DoLP MAE. The table gives the mean and
standard deviation over the frames, one row per method and model, then each model's change
against the baseline (the first --model, or --baseline NAME).
"""
import math
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .. import engine_cli, metrics, model_file
from ..evaluate import CLASSICAL_ORDER
from ..recorded import RecordedDataError, RecordedDataset


class LcdEvaluateError(Exception):
    pass


def measure_masked(s0, aolp, dolp, true_s0, true_aolp, true_dolp, mask, border=metrics.BORDER):
    """metrics.measure's Quality over the pixels of `mask` (bool [h, w], True = ground truth)
    outside the border: S0 PSNR at peak 2 and S0 MAE over them, AoLP MAE (degrees, 180-degree
    wrap) over them and over those whose true DoLP >= metrics.DOLP_MASK (0 when there are none,
    as metrics.measure), DoLP MAE. ValueError when the mask has no pixel inside the border."""
    sl = (slice(border, -border or None), slice(border, -border or None))
    k = np.asarray(mask, bool)[sl]
    if not k.any():
        raise ValueError("the mask has no valid pixel inside the %d-pixel border" % border)
    e = (np.asarray(s0, np.float64)[sl] - np.asarray(true_s0, np.float64)[sl])[k]
    d = metrics.aolp_difference(np.asarray(aolp)[sl], np.asarray(true_aolp)[sl])
    polarised = k & (np.asarray(true_dolp)[sl] >= metrics.DOLP_MASK)
    deg = 180.0 / np.pi
    mse = float((e * e).mean())
    return metrics.Quality(
        s0_psnr_db=10 * math.log10(metrics.S0_PEAK ** 2 / mse) if mse > 0 else float("inf"),
        s0_mae=float(np.abs(e).mean()),
        aolp_mae_deg=float(d[k].mean() * deg),
        aolp_mae_deg_masked=float(d[polarised].mean() * deg) if polarised.any() else 0.0,
        dolp_mae=float(np.abs(np.asarray(dolp, np.float64)[sl] - np.asarray(true_dolp, np.float64)[sl])[k].mean()))


def masked_pixels(mask, shape, border=metrics.BORDER):
    """How many pixels measure_masked uses (mask None: every pixel inside the border)."""
    sl = (slice(border, -border or None), slice(border, -border or None))
    return int(np.asarray(mask, bool)[sl].sum()) if mask is not None else int(np.ones(shape, bool)[sl].sum())


def parse_model(spec):
    """'NAME=FILE.pfadn' (or FILE: the name is its stem) -> (name, Path)."""
    label, sep, path = spec.partition("=")
    if not sep:
        label, path = Path(spec).stem, spec
    if not label or not path:
        raise LcdEvaluateError("--model %r: expected NAME=FILE.pfadn" % spec)
    return label, Path(path)


def evaluate_pairs(pairs, models, threads=1, classical=True, log=None):
    """Runs every method over the frames of `pairs`. models: [(label, path)]. Returns
    {"frames": [(name, mosaic path, masked pixel count, has mask)], "rows": [(label, kind,
    [metrics.Quality per frame])], "models": {label: ModelFile}}, kind "classical" or "model"."""
    log = log or (lambda s: None)
    if not engine_cli.available():
        raise LcdEvaluateError("polarctl not found at %s (build it, or set POLAR_BUILD_DIR / POLARCTL)"
                               % engine_cli.polarctl_path())
    labels = [label for label, _ in models]
    if len(set(labels)) != len(labels):
        raise LcdEvaluateError("--model names must differ; given: %s" % ", ".join(labels))
    loaded = {}
    for label, path in models:
        if not Path(path).is_file():
            raise LcdEvaluateError("--model %s=%s: no such file" % (label, path))
        try:
            loaded[label] = model_file.load_model_file(path)
        except Exception as e:  # the reader's errors (protobuf, format) name what is wrong, not the file
            raise LcdEvaluateError("--model %s=%s: not a readable polard model file: %s" % (label, path, e))
    try:
        ds = RecordedDataset(pairs, split="all", cache_frames=1)
    except RecordedDataError as e:
        hint = ""
        if (Path(pairs) / "held-out").is_dir():
            hint = " (lcd-truth's output: evaluate on %s, the held-out poses)" % (Path(pairs) / "held-out")
        raise LcdEvaluateError(str(e) + hint)
    methods = [m for m in CLASSICAL_ORDER if m in engine_cli.methods()] if classical else []
    runs = [(m.capitalize() if m != "ic" else "IC", "classical", m, None) for m in methods]
    runs += [(label, "model", "pfadn", Path(path)) for label, path in models]
    results = {label: [] for label, _, _, _ in runs}
    frames = []
    n = len(ds)
    with tempfile.TemporaryDirectory(prefix="polar-lcd-eval-") as tmp:
        for i in range(n):
            t = time.time()
            try:
                f, (m, s0, aolp, dolp) = ds.frame(i)
                mask = ds.mask(i)
            except RecordedDataError as e:
                raise LcdEvaluateError(str(e))
            src = Path(tmp) / ("%06d" % i) / "mosaic.tiff"
            src.parent.mkdir()
            engine_cli.write_float_tiff(src, m)
            frames.append((f.name, str(f.mosaic_path), masked_pixels(mask, m.shape), mask is not None))
            parts = []
            for label, kind, method, path in runs:
                try:
                    planes = engine_cli.demosaic_file(src, src.parent / ("out-%d" % len(parts)), method, path,
                                                      phase=f.phase, threads=threads)
                except engine_cli.EngineError as e:
                    raise LcdEvaluateError("%s (frame %s%s): %s" % (f.mosaic_path, f.name,
                                                                     (", model " + str(path)) if path else "", e))
                try:
                    q = measure_masked(planes["intensity"], planes["aolp"], planes["dolp"], s0, aolp, dolp,
                                       mask if mask is not None else np.ones(m.shape, bool))
                except ValueError as e:
                    raise LcdEvaluateError("%s: %s" % (f.dir / "mask.png" if mask is not None else f.dir, e))
                results[label].append(q)
                parts.append("%s %.2f dB %.3f°" % (label, q.s0_psnr_db, q.aolp_mae_deg_masked))
            log("frame %d/%d %s (%d pixels%s, %.1f s): %s" % (
                i + 1, n, f.name, frames[-1][2], "" if mask is not None else ", no mask: all", time.time() - t,
                "; ".join(parts)))
    return {"frames": frames, "rows": [(label, kind, results[label]) for label, kind, _, _ in runs],
            "models": loaded, "pairs": str(pairs)}


def summary(qs):
    """Mean and standard deviation over the frames: {field: (mean, std)}."""
    out = {}
    for k in ("s0_psnr_db", "s0_mae", "aolp_mae_deg_masked", "aolp_mae_deg", "dolp_mae"):
        v = np.asarray([getattr(q, k) for q in qs], np.float64)
        out[k] = (float(v.mean()), float(v.std()))
    return out


def changes(result, baseline=None):
    """[(label, dPSNR dB, dAoLP deg, relative AoLP change)] of every model against the baseline
    (default the first model): dPSNR = model - baseline (+ is better), dAoLP = model - baseline
    (- is better), relative = dAoLP / baseline's AoLP MAE."""
    models = [(label, summary(qs)) for label, kind, qs in result["rows"] if kind == "model"]
    if not models:
        return None, []
    names = [label for label, _ in models]
    base = baseline or names[0]
    if base not in names:
        raise LcdEvaluateError("--baseline %s is not one of the models (%s)" % (base, ", ".join(names)))
    b = dict(models)[base]
    out = []
    for label, s in models:
        if label == base:
            continue
        d_db = s["s0_psnr_db"][0] - b["s0_psnr_db"][0]
        d_deg = s["aolp_mae_deg_masked"][0] - b["aolp_mae_deg_masked"][0]
        rel = d_deg / b["aolp_mae_deg_masked"][0] if b["aolp_mae_deg_masked"][0] > 0 else float("nan")
        out.append((label, d_db, d_deg, rel))
    return base, out


def _fmt(pair, digits, scale=1.0):
    return "%.*f ± %.*f" % (digits, scale * pair[0], digits, scale * pair[1])


def render(result, baseline=None, command=None):
    frames = result["frames"]
    masked = sum(1 for fr in frames if fr[3])
    lines = ["# Accuracy on LCD pairs", "",
             "`%s`" % (command or "python3 -m training lcd-evaluate %s" % result["pairs"]), "",
             "%d frames of `%s` (%d with a mask, %d measured over all pixels); per frame inside the mask, "
             "an 8-pixel border ignored (training/metrics.py's definitions): S0 PSNR at peak 2, AoLP MAE in "
             "degrees with the 180° wrap over masked pixels with true DoLP >= %.2f and over all masked pixels. "
             "Mean ± standard deviation over the frames; every method runs through `polarctl demosaic`."
             % (len(frames), result["pairs"], masked, len(frames) - masked, metrics.DOLP_MASK), "",
             "| Method | S0 PSNR (dB) | S0 MAE x10^3 | AoLP MAE (°), DoLP >= %.2f | AoLP MAE (°), mask | "
             "DoLP MAE x10^3 |" % metrics.DOLP_MASK,
             "|---:|:---:|:---:|:---:|:---:|:---:|"]
    for label, kind, qs in result["rows"]:
        s = summary(qs)
        lines.append("| %s | %s | %s | %s | %s | %s |" % (
            label, _fmt(s["s0_psnr_db"], 2), _fmt(s["s0_mae"], 2, 1e3), _fmt(s["aolp_mae_deg_masked"], 3),
            _fmt(s["aolp_mae_deg"], 3), _fmt(s["dolp_mae"], 1, 1e3)))
    base, ch = changes(result, baseline)
    if ch:
        lines += ["", "## Change against %s" % base, "",
                  "Model minus %s, of the means above: S0 PSNR (+ is better), AoLP MAE (DoLP >= %.2f; - is better) "
                  "and that as a share of %s's." % (base, metrics.DOLP_MASK, base), "",
                  "| Model | S0 PSNR (dB) | AoLP MAE (°) | AoLP MAE (relative) |", "|---:|:---:|:---:|:---:|"]
        for label, d_db, d_deg, rel in ch:
            lines.append("| %s | %+.3f | %+.3f | %+.1f%% |" % (label, d_db, d_deg, 100 * rel))
    model_rows = [(label, qs) for label, kind, qs in result["rows"] if kind == "model"]
    if model_rows:
        lines += ["", "## Per frame (AoLP MAE (°), DoLP >= %.2f / S0 PSNR (dB))" % metrics.DOLP_MASK, "",
                  "| Frame | Pixels | " + " | ".join(label for label, _ in model_rows) + " |",
                  "|---:|---:|" + ":---:|" * len(model_rows)]
        for i, (name, _, pixels, _) in enumerate(frames):
            lines.append("| %s | %d | %s |" % (name, pixels, " | ".join(
                "%.3f / %.2f" % (qs[i].aolp_mae_deg_masked, qs[i].s0_psnr_db) for _, qs in model_rows)))
    if result["models"]:
        lines += ["", "## Models", ""]
        for label, m in result["models"].items():
            p = m.provenance
            lines.append("- **%s** — `%s`; source: %s; training data: %s; date %s%s." % (
                label, m.name, p.source or "-", p.training_data or "-", p.date or "-",
                ("; camera " + p.camera_serial) if p.camera_serial else ""))
    lines += ["", "Written %s (%s, %d CPU cores)." % (model_file.today(), platform.machine(), os.cpu_count() or 0), ""]
    return "\n".join(lines)


def add_arguments(p):
    p.add_argument("pairs", help="the held-out pairs: PAIRS/held-out as lcd-truth writes it (frame directories "
                                 "with mask.png), or a recording REC.h5 with truth planes")
    p.add_argument("--model", action="append", required=True, metavar="NAME=FILE.pfadn",
                   help="a model to evaluate (repeatable), e.g. before=models/pfadn-default.pfadn after=ft/model.pfadn")
    p.add_argument("--baseline", default=None, help="the model the others' change is against (default: the first)")
    p.add_argument("--output", default=None, help="markdown file to write (the table is printed too)")
    p.add_argument("--threads", type=int, default=1, help="pfadn engine threads (default 1)")
    p.add_argument("--no-classical", action="store_true", help="leave out the classical methods")


def run(args):
    try:
        models = [parse_model(s) for s in args.model]
        if args.threads < 1:
            raise LcdEvaluateError("--threads %d: expected 1 or more" % args.threads)
        if args.baseline is not None and args.baseline not in [label for label, _ in models]:
            raise LcdEvaluateError("--baseline %s is not one of the --model names (%s)"
                                   % (args.baseline, ", ".join(label for label, _ in models)))
        result = evaluate_pairs(args.pairs, models, args.threads, not args.no_classical,
                                log=lambda s: print(s, file=sys.stderr, flush=True))
        command = "python3 -m training " + " ".join(getattr(args, "argv", None) or ["lcd-evaluate", args.pairs])
        text = render(result, args.baseline, command)
    except LcdEvaluateError as e:
        sys.exit("lcd-evaluate: %s" % e)
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        Path(args.output).write_text(text)
    print(text)
    return result
