"""lcd-truth's report: PAIRS/report.json (alpha, its residuals, per pose: corners, reprojection
error, coverage of angles, masked fractions, problems) and PAIRS/report/*.png pictures:
  report/pose-NNN.png   observed S0 (naive, of image - black) | the truth S0 (remapped, matched)
                        | the truth AoLP coloured (hue = AoLP, black where masked)
  report/coverage.png   the truth AoLP histogram over all written poses' masks
  report/alpha.png      the alpha fit's RMS residual over the coarse grid (when fitted)
"""
import json
import math
import os
import platform
import time
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

COVERAGE_BINS = 12   # 15-degree bins over [-90, 90)


def coverage(aolp, mask, bins=COVERAGE_BINS):
    """Fractions of the masked pixels per AoLP bin over [-90, 90) degrees."""
    a = np.degrees(np.asarray(aolp)[np.asarray(mask, bool)])
    if a.size == 0:
        return [0.0] * bins
    hist, _ = np.histogram(a, bins=bins, range=(-90.0, 90.0))
    return [float(v) for v in hist / a.size]


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def build(session_dir, sess, spec, alpha, fit, opts, results, seconds):
    used = [r for r in results if r.used]
    total = np.zeros(COVERAGE_BINS)
    weight = 0.0
    for r in used:
        total += np.asarray(r.coverage) * r.mask_fraction
        weight += r.mask_fraction
    rep = {
        "format": "polard-lcd-truth-report", "version": 1,
        "session": str(session_dir), "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "host": platform.node(),
        "screen": [sess.screen_width, sess.screen_height], "board": spec.to_dict(),
        "alpha_deg": alpha,
        "alpha_fitted": fit is not None,
        "alpha_rms_residual_deg": fit.rms_deg if fit else None,
        "alpha_pixels": fit.pixels if fit else 0,
        "alpha_pixels_offered": fit.pixels_offered if fit else 0,
        "options": {k: v for k, v in vars(opts).items()},
        "poses_total": len(results), "poses_used": len(used),
        "poses_train": sum(r.split == "train" for r in used),
        "poses_held_out": sum(r.split == "held-out" for r in used),
        "poses_not_used": [{"pose": r.index, "problems": r.problems} for r in results if not r.used],
        "coverage_bins_deg": [-90 + 180.0 / COVERAGE_BINS * k for k in range(COVERAGE_BINS + 1)],
        "coverage": [float(v) for v in (total / weight if weight else total)],
        "seconds": seconds,
        "poses": [asdict(r) for r in results],
    }
    return _clean(rep)


def write(out_dir, rep, pictures, fit=None):
    out_dir = Path(out_dir)
    tmp = out_dir / "report.json.tmp"
    tmp.write_text(json.dumps(rep, indent=1) + "\n")
    os.replace(tmp, out_dir / "report.json")
    if not pictures:
        return
    d = out_dir / "report"
    d.mkdir(exist_ok=True)
    for name, img in pictures.items():
        cv2.imwrite(str(d / ("%s.png" % name)), img)
    cv2.imwrite(str(d / "coverage.png"), bar_chart(rep["coverage"], "truth AoLP coverage, -90..90 deg"))
    if fit is not None and fit.cost_curve:
        cv2.imwrite(str(d / "alpha.png"), curve_chart(fit.cost_curve, fit.alpha_deg))


def _grey(img, lo, hi):
    return np.clip((np.asarray(img, np.float64) - lo) / max(hi - lo, 1e-12) * 255, 0, 255).astype(np.uint8)


def aolp_colour(aolp, mask):
    """BGR uint8: hue = AoLP (-90..90 deg once round the colour wheel), black where not masked."""
    hue = ((np.degrees(np.asarray(aolp)) + 90.0) % 180.0).astype(np.uint8)   # OpenCV hue 0..179
    hsv = np.stack([hue, np.full_like(hue, 255), np.where(mask, 255, 0).astype(np.uint8)], axis=-1)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def _label(img, text):
    out = img.copy()
    cv2.putText(out, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def pose_picture(observed_s0, truth_s0, truth_aolp, mask, r, max_width=1800):
    """observed S0 | truth S0 | truth AoLP, side by side, the same grey scale for both S0s."""
    hi = float(np.percentile(observed_s0[mask], 99.5)) if mask.any() else float(np.max(observed_s0))
    a = cv2.cvtColor(_grey(observed_s0, 0, hi), cv2.COLOR_GRAY2BGR)
    b = cv2.cvtColor(_grey(truth_s0, 0, hi), cv2.COLOR_GRAY2BGR)
    c = aolp_colour(truth_aolp, mask)
    a = _label(a, "%s observed S0 (image - black)" % r.name)
    b = _label(b, "truth S0 (remapped, %s)" % (r.response or {}).get("method", ""))
    c = _label(c, "truth AoLP, mask %.0f%%" % (100 * r.mask_fraction))
    img = np.concatenate([a, np.full((a.shape[0], 4, 3), 128, np.uint8), b,
                          np.full((a.shape[0], 4, 3), 128, np.uint8), c], axis=1)
    if img.shape[1] > max_width:
        f = max_width / img.shape[1]
        img = cv2.resize(img, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
    return img


def bar_chart(values, title, size=(600, 240)):
    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    n = len(values)
    top = max(max(values), 1e-9)
    bw = (w - 40) / n
    for k, v in enumerate(values):
        x0 = int(20 + k * bw)
        y0 = int(h - 30 - (h - 60) * v / top)
        hue = np.uint8(int((k + 0.5) * 180 / n) % 180)
        colour = cv2.cvtColor(np.array([[[hue, 255, 255]]], np.uint8), cv2.COLOR_HSV2BGR)[0, 0].tolist()
        cv2.rectangle(img, (x0 + 2, y0), (int(x0 + bw) - 2, h - 30), colour, -1)
        cv2.putText(img, "%d" % (-90 + 180 * k / n), (x0, h - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1)
    cv2.putText(img, title, (20, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def curve_chart(curve, best, size=(600, 240)):
    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    xs = np.array([c[0] for c in curve])
    ys = np.array([c[1] for c in curve])
    top = max(float(ys.max()), 1e-9)
    pts = np.stack([20 + (w - 40) * xs / 180.0, h - 30 - (h - 60) * ys / top], axis=1).astype(np.int32)
    cv2.polylines(img, [pts], False, (200, 0, 0), 1, cv2.LINE_AA)
    bx = int(20 + (w - 40) * best / 180.0)
    cv2.line(img, (bx, 30), (bx, h - 30), (0, 0, 220), 1)
    cv2.putText(img, "alpha fit: RMS residual (deg, max %.1f) over alpha 0..180; best %.3f deg" % (top, best),
                (20, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return img
