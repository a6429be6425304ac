"""The screen's polarisation angle alpha, fitted jointly over all poses, and the projected AoLP
model (docs/lcd-calibration.md, "Conventions").

Model: the screen emits light polarised along e = (cos a, -sin a) in screen coordinates (u right,
v down; a from +u towards -v). At a sensor pixel whose preimage is (u, v) the direction is
d = J e, J = d(x, y)/d(u, v) of the homography at (u, v), and the AoLP is atan2(-d_y, d_x) wrapped
into [-pi/2, pi/2) (the project's convention: from +x towards -y, scene/scene.h).

Fit: minimise sum over pixels of wrap(naive AoLP - model AoLP(alpha))^2, wrap into [-pi/2, pi/2)
(the AoLP is an axis): a coarse grid over alpha in [0, 180) deg (2-degree steps), then
golden-section search on the bracket around the grid's best (the cost is smooth there), then
optionally once more (+-1 deg) without the pixels whose residual is an outlier (edges of the shown image, where the naive demosaic's AoLP is
wrong). numpy only.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from .stokes import wrap


def homography_jacobian(h, x, y):
    """(Ju, Jv): the columns d(x, y)/du and d(x, y)/dv of screen -> sensor homography `h` at the
    sensor points (x, y) (arrays, sensor coordinates), each [..., 2]. Since x = (h1 . U) / (h3 . U)
    with U = (u, v, 1): dx/du_j = (h1j - x h3j) / w, w = h3 . U = 1 / (h3' . X) for h' = inverse(h)."""
    h = np.asarray(h, np.float64)
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    hi = np.linalg.inv(h)
    w = 1.0 / (hi[2, 0] * x + hi[2, 1] * y + hi[2, 2])   # h3 . U at the preimage, up to h's scale
    ju = np.stack([(h[0, 0] - x * h[2, 0]) / w, (h[1, 0] - y * h[2, 0]) / w], axis=-1)
    jv = np.stack([(h[0, 1] - x * h[2, 1]) / w, (h[1, 1] - y * h[2, 1]) / w], axis=-1)
    return ju, jv


def model_aolp(alpha_deg, ju, jv):
    """AoLP (radians, [-pi/2, pi/2)) of the screen's polarisation alpha projected by J = [ju jv]."""
    a = math.radians(alpha_deg)
    d = math.cos(a) * np.asarray(ju) - math.sin(a) * np.asarray(jv)
    return wrap(np.arctan2(-d[..., 1], d[..., 0]))


def model_cos_sin_2a(alpha_deg, ju, jv):
    """(cos 2A, sin 2A) of the model AoLP A, without trigonometry per pixel."""
    a = math.radians(alpha_deg)
    d = math.cos(a) * np.asarray(ju) - math.sin(a) * np.asarray(jv)
    dx, dy = d[..., 0], d[..., 1]
    n = dx * dx + dy * dy
    return (dx * dx - dy * dy) / n, -2.0 * dx * dy / n


@dataclass
class PoseSamples:
    """One pose's pixels for the fit: Jacobian columns at them and their naive AoLP."""
    name: str
    ju: np.ndarray      # [N, 2]
    jv: np.ndarray      # [N, 2]
    aolp: np.ndarray    # [N] radians


@dataclass
class AlphaFit:
    alpha_deg: float                 # in [0, 180)
    rms_deg: float                   # RMS wrapped residual over the pixels used
    per_pose_rms_deg: dict           # name -> RMS residual (deg) over that pose's pixels used
    per_pose_mean_deg: dict          # name -> mean residual (deg): a pose-dependent bias shows here
    pixels: int                      # pixels used (after the outlier pass)
    pixels_offered: int
    cost_curve: list = field(default_factory=list)   # [(alpha_deg, rms_deg)] of the coarse grid


def _residuals(alpha_deg, ju, jv, aolp):
    return wrap(aolp - model_aolp(alpha_deg, ju, jv))


def _cost(alpha_deg, ju, jv, aolp):
    r = _residuals(alpha_deg, ju, jv, aolp)
    return float(np.mean(r * r))


def _golden(f, lo, hi, tol=1e-5):
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def fit_alpha(poses, grid_step_deg=2.0, outlier_deg=None, max_pixels=200000, seed=0):
    """AlphaFit over `poses` ([PoseSamples]). `outlier_deg`: after the first fit, pixels whose
    |residual| exceeds max(outlier_deg, 4 x the first fit's robust sigma, 1.4826 x the median
    |residual|) are dropped and the fit is redone
    (None: one pass). At most `max_pixels` are used, drawn evenly from every pose (fixed seed)."""
    poses = [p for p in poses if len(p.aolp)]
    if not poses:
        raise ValueError("alpha fit: no pixels (no accepted pose with well-lit screen pixels)")
    per = max(1, max_pixels // len(poses))
    rng = np.random.default_rng(seed)
    ju, jv, ao, who = [], [], [], []
    for k, p in enumerate(poses):
        idx = np.arange(len(p.aolp))
        if len(idx) > per:
            idx = np.sort(rng.choice(len(idx), per, replace=False))
        ju.append(np.asarray(p.ju, np.float64)[idx])
        jv.append(np.asarray(p.jv, np.float64)[idx])
        ao.append(np.asarray(p.aolp, np.float64)[idx])
        who.append(np.full(len(idx), k))
    ju, jv, ao, who = (np.concatenate(v) for v in (ju, jv, ao, who))
    offered = len(ao)

    grid = np.arange(0.0, 180.0, grid_step_deg)
    costs = np.array([_cost(a, ju, jv, ao) for a in grid])
    k = int(np.argmin(costs))
    curve = [(float(a), float(math.degrees(math.sqrt(c)))) for a, c in zip(grid, costs)]
    alpha = _golden(lambda a: _cost(a, ju, jv, ao), grid[k] - grid_step_deg, grid[k] + grid_step_deg) % 180.0
    if outlier_deg is not None:
        r = _residuals(alpha, ju, jv, ao)
        sigma = 1.4826 * float(np.median(np.abs(r)))     # robust: the outliers do not widen it
        keep = np.abs(r) <= max(math.radians(outlier_deg), 4 * sigma)
        if keep.sum() >= 0.5 * len(keep):
            ju, jv, ao, who = ju[keep], jv[keep], ao[keep], who[keep]
            # the outliers move the minimum by far less than the bracket
            alpha = _golden(lambda a: _cost(a, ju, jv, ao), alpha - 1.0, alpha + 1.0) % 180.0
    r = _residuals(alpha, ju, jv, ao)
    per_rms, per_mean = {}, {}
    for k, p in enumerate(poses):
        rk = r[who == k]
        per_rms[p.name] = float(np.degrees(np.sqrt(np.mean(rk * rk)))) if len(rk) else float("nan")
        per_mean[p.name] = float(np.degrees(np.mean(rk))) if len(rk) else float("nan")
    return AlphaFit(alpha_deg=float(alpha), rms_deg=float(np.degrees(np.sqrt(np.mean(r * r)))),
                    per_pose_rms_deg=per_rms, per_pose_mean_deg=per_mean, pixels=int(len(r)),
                    pixels_offered=int(offered), cost_curve=curve)
