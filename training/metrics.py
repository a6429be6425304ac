"""Accuracy against ground truth, with exactly the definitions of
daemon/core/quality_metrics.cpp (the paper's Table I): S0 PSNR at peak 2 and S0 MAE, AoLP
mean absolute error in degrees with the 180-degree wrap, over all pixels and over pixels
whose true DoLP >= 0.05; an 8-pixel border is ignored."""
from dataclasses import dataclass

import numpy as np

BORDER = 8
S0_PEAK = 2.0
DOLP_MASK = 0.05


def aolp_difference(a, b):
    """Smallest difference of angles of period pi, radians, in [0, pi/2]."""
    d = np.fmod(np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64)), np.pi)
    return np.where(d > np.pi / 2, np.pi - d, d)


@dataclass
class Quality:
    s0_psnr_db: float
    s0_mae: float
    aolp_mae_deg: float
    aolp_mae_deg_masked: float
    dolp_mae: float


def measure(s0, aolp, dolp, true_s0, true_aolp, true_dolp, border=BORDER):
    sl = (slice(border, -border or None), slice(border, -border or None))
    e = np.asarray(s0, np.float64)[sl] - np.asarray(true_s0, np.float64)[sl]
    d = aolp_difference(np.asarray(aolp)[sl], np.asarray(true_aolp)[sl])
    mask = np.asarray(true_dolp)[sl] >= DOLP_MASK
    deg = 180.0 / np.pi
    return Quality(
        s0_psnr_db=s0_psnr_db(s0, true_s0, border),
        s0_mae=float(np.abs(e).mean()),
        aolp_mae_deg=float(d.mean() * deg),
        aolp_mae_deg_masked=float(d[mask].mean() * deg) if mask.any() else 0.0,
        dolp_mae=float(np.abs(np.asarray(dolp, np.float64)[sl] - np.asarray(true_dolp, np.float64)[sl]).mean()))


def s0_gain(s0, true_s0, border=BORDER):
    """Least-squares gain g minimising |g * s0 - true_s0|^2: how far a method's intensity scale
    is from S0 (1 for a method that keeps the convention; a model trained on data of another
    radiometric scale gives a constant g != 1)."""
    sl = (slice(border, -border or None), slice(border, -border or None))
    a = np.asarray(s0, np.float64)[sl]
    b = np.asarray(true_s0, np.float64)[sl]
    den = float((a * a).sum())
    return float((a * b).sum() / den) if den > 0 else float("nan")


def s0_psnr_db(s0, true_s0, border=BORDER):
    sl = (slice(border, -border or None), slice(border, -border or None))
    e = np.asarray(s0, np.float64)[sl] - np.asarray(true_s0, np.float64)[sl]
    mse = float((e * e).mean())
    return 10 * np.log10(S0_PEAK ** 2 / mse) if mse > 0 else float("inf")


def sigma_coverage(aolp, aolp_sigma, validity, true_aolp, border=BORDER):
    """(pixels, valid pixels, valid pixels within +-1 sigma) of the confidence planes
    (docs/confidence.md): valid pixels have validity 0; within, the true AoLP lies within
    aolp_sigma of the estimate (68.3% of the valid ones for a calibrated sigma)."""
    sl = (slice(border, -border or None), slice(border, -border or None))
    valid = np.asarray(validity)[sl] == 0
    d = aolp_difference(np.asarray(aolp)[sl], np.asarray(true_aolp)[sl])
    within = d <= np.asarray(aolp_sigma, np.float64)[sl]
    return int(valid.size), int(valid.sum()), int((within & valid).sum())
