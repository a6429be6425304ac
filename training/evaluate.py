"""Accuracy of every demosaicing method on a held-out synthetic set, through the product's
own code (`polarctl demosaic`), in the layout of the paper's Table I; writes docs/accuracy.md.

The set is made of held-out photos (sources.is_held_out) and the held-out procedural seed
stream, so no image of it is ever used in training. Each image is a directory in the
polar-synth layout (mosaic.tiff, truth_s0/aolp/dolp.tiff, meta.json).
"""
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from . import engine_cli, metrics, model_file, sources, synthetic

EVAL_SEED = 0x5E7
SET_VERSION = 3
# A well-exposed camera: the brightest polariser pixel of an image at 40-100% of full scale.
EVAL_PEAK_RANGE = (0.4, 1.0)
REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_MODEL = REPO_ROOT / "models" / "pfadn-default.pfadn"
DEFAULT_MODEL_LABEL = "PFADN default model (models/pfadn-default.pfadn)"
# Paper's Table I order for the classical methods; "ic" appears when polarctl offers it.
CLASSICAL_ORDER = ["superpixel", "bilinear", "bicubic", "ic"]
# |g - 1| beyond which the intensity-scale section names a method (see render()).
GAIN_TOLERANCE = 0.02


def make_eval_set(directory, count=32, size=(256, 256), seed=0):
    """Writes (or reuses, when its index.json matches) the held-out evaluation set."""
    d = Path(directory)
    held_out = sources.photo_paths("held_out")
    index = {"version": SET_VERSION, "count": count, "size": list(size), "seed": seed,
             "photos": [os.path.basename(p[0]) for p in held_out]}
    if (d / "index.json").is_file():
        try:
            old = json.loads((d / "index.json").read_text())
        except ValueError:
            old = None
        if old and {k: old.get(k) for k in index} == index:
            return old
        shutil.rmtree(d)
    d.mkdir(parents=True, exist_ok=True)
    photos = sources.load_photos("held_out")
    images = []
    for i in range(count):
        s = synthetic.make_sample("held_out", EVAL_SEED + seed, i, size, photos=photos, peak_range=EVAL_PEAK_RANGE)
        sub = d / ("%03d" % i)
        sub.mkdir(exist_ok=True)
        engine_cli.write_float_tiff(sub / "mosaic.tiff", s.mosaic)
        engine_cli.write_float_tiff(sub / "truth_s0.tiff", s.s0)
        engine_cli.write_float_tiff(sub / "truth_aolp.tiff", s.aolp)
        engine_cli.write_float_tiff(sub / "truth_dolp.tiff", s.dolp)
        (sub / "meta.json").write_text(json.dumps({"source": s.source, "bits": 0, "quantised_to_bits": s.bits,
                                                   "phase": "0,0", "full_well_electrons": s.full_well,
                                                   "read_noise_electrons": s.read_noise}) + "\n")
        images.append({"dir": sub.name, "source": s.source, "bits": s.bits, "full_well": s.full_well,
                       "read_noise": s.read_noise})
    index["images"] = images
    (d / "index.json").write_text(json.dumps(index, indent=1) + "\n")
    return index


# A noiseless image's sigma: the noise model with (practically) no shot or read noise.
NOISELESS = (1e12, 0.0)


def evaluate_method(set_dir, index, method, model=None, threads=1, precision="fp32"):
    """Per-image metrics.Quality of one method (and model, in one precision of the PFADN
    layers) over the set; per image the least-squares S0 gain with the S0 PSNR after it
    ([(gain, psnr_db)]); and per image the confidence planes' (valid pixels, of which within
    +-1 sigma) with the pixel count (metrics.sigma_coverage), their noise model being the
    image's own (the full well and read noise drawn)."""
    out, gains, coverage = [], [], []  # coverage: (pixels, valid, within) per image
    with tempfile.TemporaryDirectory(prefix="polar-eval-") as tmp:
        for img in index["images"]:
            sub = Path(set_dir) / img["dir"]
            noise = (img["full_well"], img["read_noise"]) if img.get("full_well") else NOISELESS
            planes = engine_cli.demosaic_file(sub / "mosaic.tiff", Path(tmp) / img["dir"], method, model,
                                              threads=threads, precision=None if precision == "fp32" else precision,
                                              confidence=noise)
            truth = {k: engine_cli.read_float_tiff(sub / ("truth_%s.tiff" % k)) for k in ("s0", "aolp", "dolp")}
            out.append(metrics.measure(planes["intensity"], planes["aolp"], planes["dolp"],
                                       truth["s0"], truth["aolp"], truth["dolp"]))
            g = metrics.s0_gain(planes["intensity"], truth["s0"])
            gains.append((g, metrics.s0_psnr_db(g * planes["intensity"], truth["s0"])))
            coverage.append(metrics.sigma_coverage(planes["aolp"], planes["aolp_sigma"], planes["validity"],
                                                   truth["aolp"]))
    return out, gains, coverage


def summarise(measured):
    qs, gains, coverage = measured
    def ms(values):
        v = np.asarray(values, np.float64)
        return float(v.mean()), float(v.std())
    return {"s0_psnr_db": ms([q.s0_psnr_db for q in qs]), "s0_mae_x1e3": ms([1e3 * q.s0_mae for q in qs]),
            "aolp_mae_deg_masked": ms([q.aolp_mae_deg_masked for q in qs]),
            "aolp_mae_deg": ms([q.aolp_mae_deg for q in qs]), "images": len(qs),
            "s0_gain": ms([g for g, _ in gains]), "s0_psnr_db_gain_removed": ms([p for _, p in gains]),
            "dolp_mae": ms([q.dolp_mae for q in qs]),
            # Pooled over the set's valid pixels, as a fraction; and the valid share of all pixels.
            "sigma_coverage": sum(c[2] for c in coverage) / max(sum(c[1] for c in coverage), 1),
            "valid_fraction": sum(c[1] for c in coverage) / max(sum(c[0] for c in coverage), 1)}


def import_keras_models(keras_dir, work_dir):
    """Imports the authors' Keras files found in keras_dir with polarctl; [(label, path)]."""
    out = []
    for h5 in sorted(Path(keras_dir).glob("*.h5")) if keras_dir and Path(keras_dir).is_dir() else []:
        dst = Path(work_dir) / (h5.stem + ".pfadn")
        engine_cli.import_keras(h5, dst)
        out.append(("PFADN authors' %s (imported)" % h5.stem, dst))
    return out


def precision_label(label, precision):
    """The row of a model in a precision: fp32 keeps the model's own label."""
    return label if precision == "fp32" else "%s, %s" % (label, precision)


def run(set_dir, output=None, count=32, size=(256, 256), models=(), include_default=True, keras_dir=None,
        threads=1, command=None, log=print, precisions=("fp32",)):
    if not engine_cli.available():
        raise engine_cli.EngineError("polarctl not found at %s" % engine_cli.polarctl_path())
    index = make_eval_set(set_dir, count, size)
    offered = engine_cli.methods()
    rows = []
    for method in CLASSICAL_ORDER:
        if method in offered:
            t = time.time()
            rows.append((method.capitalize() if method != "ic" else "IC", summarise(evaluate_method(set_dir, index, method))))
            log("%-40s %6.1f s" % (method, time.time() - t))
    model_list = []
    if include_default and DEFAULT_MODEL.is_file():
        model_list.append((DEFAULT_MODEL_LABEL, DEFAULT_MODEL))
    model_list += [(label, Path(path)) for label, path in models]
    with tempfile.TemporaryDirectory(prefix="polar-eval-models-") as work:
        model_list += import_keras_models(keras_dir, work)
        provenance = {}
        for label, path in model_list:
            m = model_file.load_model_file(path)
            provenance[label] = m
            for precision in precisions:
                t = time.time()
                rows.append((precision_label(label, precision),
                             summarise(evaluate_method(set_dir, index, "pfadn", path, threads, precision))))
                log("%-40s %6.1f s" % (precision_label(label, precision), time.time() - t))
    text = render(rows, index, set_dir, provenance, command, precisions)
    if output:
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        Path(output).write_text(text)
    return rows, text


def _fmt(pair, digits):
    return "%.*f ± %.*f" % (digits, pair[0], digits, pair[1])


def acceptance(rows):
    """The issue's bar for the default model: >= bicubic + 1 dB S0 PSNR and <= 0.6 x
    bilinear's DoLP-masked AoLP MAE."""
    by = dict(rows)
    if DEFAULT_MODEL_LABEL not in by or "Bicubic" not in by or "Bilinear" not in by:
        return None
    d, bic, bil = by[DEFAULT_MODEL_LABEL], by["Bicubic"], by["Bilinear"]
    psnr_gain = d["s0_psnr_db"][0] - bic["s0_psnr_db"][0]
    ratio = d["aolp_mae_deg_masked"][0] / max(bil["aolp_mae_deg_masked"][0], 1e-12)
    return psnr_gain, ratio, psnr_gain >= 1.0 and ratio <= 0.6


# The bound on a reduced precision's loss against fp32 (issue 20).
PRECISION_BOUND_DB = 0.05
PRECISION_BOUND_DEG = 0.05


def precision_losses(rows, provenance, precisions):
    """[(model label, precision, S0 PSNR loss dB, AoLP MAE (DoLP >= 0.05) loss deg, within)]:
    fp32's mean minus the precision's for PSNR, the precision's minus fp32's for the MAE."""
    by = dict(rows)
    out = []
    for label in provenance:
        for precision in precisions:
            if precision == "fp32" or label not in by or precision_label(label, precision) not in by:
                continue
            ref, red = by[label], by[precision_label(label, precision)]
            db = ref["s0_psnr_db"][0] - red["s0_psnr_db"][0]
            deg = red["aolp_mae_deg_masked"][0] - ref["aolp_mae_deg_masked"][0]
            out.append((label, precision, db, deg, db <= PRECISION_BOUND_DB and deg <= PRECISION_BOUND_DEG))
    return out


def render(rows, index, set_dir, provenance, command, precisions=("fp32",)):
    kinds = {}
    for img in index["images"]:
        k = img["source"].split(":")[0]
        kinds[k] = kinds.get(k, 0) + 1
    bits = {}
    for img in index["images"]:
        bits[img["bits"] or "float"] = bits.get(img["bits"] or "float", 0) + 1
    lines = [
        "# Demosaicing accuracy",
        "",
        "Generated by `training/evaluate` — do not edit by hand. Regenerate with:",
        "",
        "```sh",
        command or "POLAR_BUILD_DIR=build /usr/bin/python3 -m training evaluate --output docs/accuracy.md",
        "```",
        "",
        "Layout of the paper's Table I (Pistellato et al., IEEE TIP 2022): mean ± standard deviation over the",
        "images of the set. S0 PSNR at peak 2 (full-scale S0) and S0 MAE in normalised units x 10^3; AoLP MAE",
        "in degrees with the 180° wrap, over pixels with true DoLP >= 0.05 and over all pixels; an 8-pixel",
        "border is ignored (the definitions of daemon/core/quality_metrics.cpp). Every method runs through",
        "`polarctl demosaic`, i.e. the product's own code.",
        "",
        "",
        "The last two columns are polard's per-pixel confidence (docs/confidence.md), computed with each",
        "image's own noise model (the full well and read noise it was drawn with, as polard would use the",
        "camera's gain): the share of pixels the validity plane marks valid, and the share of those whose",
        "true AoLP lies within ±1 aolp_sigma (68.3% for a calibrated sigma), pooled over the set. The",
        "sigma's gains were fitted on rendered scenes (`polar-confidence-bench --fit`), never on this set.",
        "",
        "| Method | S0 PSNR (dB) | S0 MAE x10^3 | AoLP MAE (°), DoLP >= 0.05 | AoLP MAE (°), all | DoLP MAE x10^3 "
        "| Valid pixels | AoLP within ±1σ |",
        "|---:|:---:|:---:|:---:|:---:|:---:|:---:|:---:|",
    ]
    for label, s in rows:
        lines.append("| %s | %s | %s | %s | %s | %s | %.1f%% | %.1f%% |" % (
            label, _fmt(s["s0_psnr_db"], 2), _fmt(s["s0_mae_x1e3"], 2), _fmt(s["aolp_mae_deg_masked"], 2),
            _fmt(s["aolp_mae_deg"], 2), _fmt((1e3 * s["dolp_mae"][0], 1e3 * s["dolp_mae"][1]), 1),
            100 * s["valid_fraction"], 100 * s["sigma_coverage"]))
    lines += ["", "## The set", "",
              "%d held-out synthetic images of %dx%d pixels (training/synthetic.py, seed stream `held_out`, "
              "set seed %d, set version %d): %s; mosaics quantised as %s. Photos (held out from training by "
              "file-name hash, training/sources.py): %s." % (
                  len(index["images"]), index["size"][1], index["size"][0], index["seed"], index["version"],
                  ", ".join("%d %s" % (n, k) for k, n in sorted(kinds.items())),
                  ", ".join("%s: %d" % (("%d-bit" % k) if k != "float" else "unquantised", n)
                            for k, n in sorted(bits.items(), key=lambda kv: str(kv[0]))),
                  ", ".join(index["photos"]) or "none installed"),
              "Shot and read noise as in training; exposure: the brightest polariser pixel of each image at "
              "%d-%d%% of full scale, so S0 reaches up to 2. The set is written to `%s` and reused while its "
              "parameters match." % (100 * EVAL_PEAK_RANGE[0], 100 * EVAL_PEAK_RANGE[1], set_dir)]
    if provenance:
        lines += ["", "## Models", ""]
        for label, m in provenance.items():
            p = m.provenance
            lines.append("- **%s** — `%s`; source: %s; training data: %s; date %s%s." % (
                label, m.name, p.source or "-", p.training_data or "-", p.date or "-",
                ("; notes: " + p.notes) if p.notes else ""))
    scaled = [(label, s) for label, s in rows if abs(s["s0_gain"][0] - 1.0) > GAIN_TOLERANCE]
    if scaled:
        lines += ["", "## Intensity scale", "",
                  "The least-squares gain g that best maps a method's intensity onto the true S0 is 1 within "
                  "%.0f%% for every method not listed here. A model whose gain is far from 1 on every image "
                  "was trained on data of another radiometric scale (for a real camera, the ground truth's "
                  "units); its S0 columns above measure that scale as much as its demosaicing. With the "
                  "gain removed per image:" % (100 * GAIN_TOLERANCE), ""]
        for label, s in scaled:
            lines.append("- %s: g = %s; S0 PSNR with g removed %s dB." % (
                label, _fmt(s["s0_gain"], 3), _fmt(s["s0_psnr_db_gain_removed"], 2)))
    acc = acceptance(rows)
    if acc:
        gain, ratio, ok = acc
        lines += ["", "## Acceptance (issue 5)", "",
                  "Default model vs bicubic: %+.2f dB S0 PSNR (needs >= +1 dB); AoLP MAE (DoLP >= 0.05) = %.3f x "
                  "bilinear's (needs <= 0.6): **%s**." % (gain, ratio, "pass" if ok else "FAIL")]
    losses = precision_losses(rows, provenance, precisions)
    if losses:
        lines += ["", "## Reduced precision (issue 20)", "",
                  "The PFADN rows marked with a precision ran the same model with the layers in that precision "
                  "(`polarctl demosaic --precision`, `[demosaic] precision`); unmarked PFADN rows are fp32. bf16: "
                  "the convolutions kernels/pfadn_layers_bf16.h covers take bf16 inputs and weights (round to "
                  "nearest even) with fp32 accumulation; the other layers stay fp32. Loss against fp32 = the "
                  "difference of the means above; the bound is <= %.2f dB S0 PSNR and <= %.2f° AoLP MAE "
                  "(DoLP >= 0.05). These figures are measured here only: which layers run in bf16 was chosen on "
                  "images of the training split, never on this set." % (PRECISION_BOUND_DB, PRECISION_BOUND_DEG),
                  "",
                  "| Model | Precision | S0 PSNR loss (dB) | AoLP MAE loss (°), DoLP >= 0.05 | Within the bound |",
                  "|---:|:---:|:---:|:---:|:---:|"]
        for label, precision, db, deg, ok in losses:
            lines.append("| %s | %s | %.3f | %.3f | %s |" % (label, precision, db, deg, "yes" if ok else "**no**"))
    lines += ["", "Written %s (%s, %d CPU cores)." % (model_file.today(), platform.machine(), os.cpu_count() or 0), ""]
    return "\n".join(lines)
