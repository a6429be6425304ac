"""`python3 -m training lcd-truth SESSION -o PAIRS [--held-out-every 4]`: the PFADN paper's ground
truth ("Acquiring the Training Data") from an LCD session (training/lcd/session.py), written as
training pairs in the recorded-frame layout (docs/training.md, training/recorded.py) plus a report.

Per pose (docs/lcd-calibration.md, "Conventions"):
 1. every capture's frames averaged; black subtracted: the image capture's normalised mosaic is
    (image - black) / (2^bits - 1), written clipped at 0 as mosaic.tiff;
 2. the ChArUco board found in the naive S0 of (board - black) (board.detect_board): homography
    screen -> sensor from its corners; a pose where it is not found (or fits badly) is reported
    and not written; then refined by ECC alignment of the whole shown board to that S0
    (board.refine_homography; corners alone are off by up to ~0.5 px on noisy low-resolution
    captures, which costs S0 accuracy at the shown image's edges);
 3. the shown image remapped into the sensor grid (cv2.warpPerspective, INTER_LINEAR; sensor
    pixel (i, j) centred at (i + 0.5, j + 0.5) samples the shown image at its preimage, screen
    pixel (k, l) centred at (k + 0.5, l + 0.5)); the screen mask is where the preimage is on the
    screen, eroded by --edge-px sensor pixels (the demosaic and the bilinear sampling mix the
    outside in there);
 4. alpha (the screen's polarisation angle) fitted jointly over all the poses' flat, well-lit
    screen pixels (alpha_fit.py) unless --alpha-deg gives it; AoLP per pixel from the projected
    polarisation direction d = J e;
 5. S0: the screen's response f (remapped shown value p -> observed S0) per pose, applied to the
    remapped image. The paper matches the remapped image's histogram to the observed S0's. That
    is biased here: the observed S0 is noisy and demosaiced, and matching its CDF maps the
    remapped image onto the distribution of *signal plus noise plus demosaic blur*, which is
    wider than the signal's (dark values come out darker, bright ones brighter; measured on the
    tests' noisy 12-bit sessions: 0.9-1.7% mean error against 0.07-0.2% for the fit below; the
    target is 1%). The default
    (--s0-matching fit) fits the monotone mapping as binned conditional means instead, on the
    mosaic itself: with the black subtracted the screen's light is fully polarised at the known
    AoLP A, so each raw pixel behind filter theta is I = f(p) g, g = (1 + cos 2(A - theta)) / 2 for
    ideal filters; f is piecewise linear in p (hat functions on 48 knots, half of them at p's
    quantiles), first fitted by least
    squares to the sums of 2x2 blocks (noise averages out, the filters' modulation nearly
    cancels). The camera's filters are not ideal (polariser angle offsets move the total
    transmission with A: +-1.5% for offsets of ~1 deg; crosstalk lowers the modulation), so then
    g = 0.5 + a_k cos 2(A - theta) + b_k sin 2(A - theta) per filter k, one camera's, is fitted
    together with every pose's f by Gauss-Newton on the raw pixels (the poses' different AoLPs
    tell the two apart); report.json gives the filters' offsets and modulation
    (--nominal-filters keeps the ideal ones). Each f is then made monotone (pool adjacent
    violators).
    --s0-matching cdf gives the paper's plain CDF matching for comparison.
 6. masks: outside the (eroded) screen, saturated (a code >= --saturation of full scale in the
    3x3 window of any image-capture frame), too dark (truth S0 < --dark).
"""
import json
import math
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .. import recorded
from ..synthetic import filter_angles
from . import alpha_fit, report as report_mod, session as session_mod, stokes
from .board import BoardError, BoardSpec, apply_homography, detect_board, refine_homography

S0_MATCHING_WHY = {
    "fit": "the screen's response f (shown value -> S0) fitted per pose as binned conditional means on the raw "
           "mosaic (piecewise linear, monotone), with the camera's filter offsets/modulation fitted jointly; the "
           "paper's histogram (CDF) matching to the observed S0 is biased by the observed S0's noise and demosaic "
           "blur, which widen its distribution (about 1-2% mean S0 error on noisy 12-bit simulated sessions, "
           "against 0.1-0.2% for the fit)",
    "cdf": "the paper's histogram matching of the remapped image to the observed (naive, bilinear) S0; biased by "
           "the observed S0's noise (see --s0-matching fit)",
}
PAIR_FILES = ("mosaic.tiff", "truth_s0.tiff", "truth_aolp.tiff", "truth_dolp.tiff", "mask.png", "meta.json")
SPLITS = ("train", "held-out")


class TruthError(Exception):
    """A session (or output directory) lcd-truth cannot use; the message names the file/field."""


def add_arguments(p):
    p.add_argument("session", help="the session directory (lcd-acquire's output)")
    p.add_argument("-o", "--output", required=True, metavar="PAIRS",
                   help="output directory: train/, held-out/, report.json, report/")
    p.add_argument("--held-out-every", type=int, default=4, metavar="N",
                   help="every Nth pose (index %% N == N-1: 3, 7, 11, ...) goes to held-out/ (0: none; default 4)")
    p.add_argument("--edge-px", type=int, default=3, help="sensor pixels taken off the screen's edge (default 3)")
    p.add_argument("--saturation", type=float, default=0.995,
                   help="a code at or above this fraction of full scale is saturated (default 0.995)")
    p.add_argument("--dark", type=float, default=0.01,
                   help="truth S0 (normalised) below this is too dark (default 0.01)")
    p.add_argument("--s0-matching", choices=("fit", "cdf"), default="fit",
                   help="fit: monotone response fitted on the mosaic (default); cdf: the paper's histogram matching")
    p.add_argument("--alpha-deg", type=float, default=None, help="use this alpha instead of fitting it")
    p.add_argument("--max-reprojection-px", type=float, default=1.5,
                   help="a pose whose board fit has a larger RMS reprojection error is not used (default 1.5)")
    p.add_argument("--include-flagged", action="store_true",
                   help="also use poses the acquisition listed problems for")
    p.add_argument("--overwrite", action="store_true",
                   help="write into an existing PAIRS, replacing the pose directories an earlier run wrote")
    p.add_argument("--no-pictures", action="store_true", help="report.json only, no report/*.png")
    p.add_argument("--nominal-filters", action="store_true",
                   help="fit the S0 response assuming ideal 0/45/90/135 filters (default: their angle offsets and "
                        "modulation are fitted too, jointly over the poses)")
    p.add_argument("--no-refine", action="store_true",
                   help="use the ChArUco corners' homography as it is (default: refined by ECC on the whole board)")


@dataclass
class Options:
    held_out_every: int = 4
    edge_px: int = 3
    saturation: float = 0.995
    dark: float = 0.01
    s0_matching: str = "fit"
    alpha_deg: float = None
    max_reprojection_px: float = 1.5
    include_flagged: bool = False
    overwrite: bool = False
    pictures: bool = True
    refine: bool = True
    model_filters: bool = True

    def check(self):
        if not (isinstance(self.held_out_every, int) and 0 <= self.held_out_every <= 1000):
            raise TruthError("--held-out-every %r; accepted: 0 (none) .. 1000" % self.held_out_every)
        if not 0 <= self.edge_px <= 64:
            raise TruthError("--edge-px %r; accepted: 0..64" % self.edge_px)
        if not 0.5 <= self.saturation <= 1.0:
            raise TruthError("--saturation %r; accepted: 0.5..1" % self.saturation)
        if not 0 <= self.dark < 1:
            raise TruthError("--dark %r; accepted: 0 <= dark < 1" % self.dark)
        if self.alpha_deg is not None and not math.isfinite(self.alpha_deg):
            raise TruthError("--alpha-deg %r; accepted: a finite angle in degrees" % self.alpha_deg)
        if not self.max_reprojection_px > 0:
            raise TruthError("--max-reprojection-px %r; accepted: > 0" % self.max_reprojection_px)


# ---------------------------------------------------------------------------------------------
# Captures


@dataclass
class Capture:
    mean: np.ndarray         # float64 [h, w] codes averaged over the frames
    maximum: np.ndarray      # uint16 [h, w] the largest code of any frame
    bits: int
    phase: tuple
    frames: int


def _camera_bits(camera, where):
    b = camera.get("pixel_bits") if isinstance(camera, dict) else None
    if b is None:
        return None
    if not (isinstance(b, int) and not isinstance(b, bool) and 1 <= b <= 16):
        raise TruthError("%s: field 'camera.pixel_bits' is %r; accepted: an integer 1..16" % (where, b))
    return b


def _camera_phase(camera, where):
    ph = camera.get("phase") if isinstance(camera, dict) else None
    if ph is None:
        return None
    if isinstance(ph, (list, tuple)) and len(ph) == 2:
        ph = "%s,%s" % tuple(ph)
    try:
        return recorded.parse_phase(ph)
    except recorded.RecordedDataError as e:
        raise TruthError("%s: field 'camera.phase': %s" % (where, e)) from None


def read_capture_set(session_dir, sess, pose, kind):
    """The frames of one pose's capture kind, averaged (Capture); TruthError names the bad file."""
    where = session_mod.session_path(session_dir)
    cam_bits = _camera_bits(sess.camera, where)
    cam_phase = _camera_phase(sess.camera, where)
    total, maximum, bits, phase, shape = None, None, None, None, None
    for k in range(sess.frames_per_image):
        d = session_mod.capture_dir(session_dir, pose.index, kind, k)
        try:
            raw, meta = session_mod.read_capture(d)
        except session_mod.SessionError as e:
            raise TruthError(str(e)) from None
        mw = "%s/metadata.json" % d
        b = meta.get("pixel_bits", cam_bits)
        if not (isinstance(b, int) and not isinstance(b, bool) and 1 <= b <= 16):
            raise TruthError("%s: field 'pixel_bits' is %r; accepted: an integer 1..16 (or session.json's "
                             "camera.pixel_bits)" % (mw, b))
        if cam_bits is not None and b != cam_bits:
            raise TruthError("%s: pixel_bits %d, but session.json's camera.pixel_bits is %d" % (mw, b, cam_bits))
        if "mosaic_phase" in meta:
            try:
                ph = stokes.phase_from_metadata(meta, mw)
            except stokes.PhaseError as e:
                raise TruthError(str(e)) from None
            if cam_phase is not None and ph != cam_phase:
                raise TruthError("%s: mosaic phase %d,%d, but session.json's camera.phase is %d,%d"
                                 % ((mw,) + ph + cam_phase))
        elif cam_phase is not None:
            ph = cam_phase
        else:
            raise TruthError("%s: field 'mosaic_phase' is missing (and session.json's camera has no 'phase')" % mw)
        full = (1 << b) - 1
        top = int(raw.max())
        if top > full:
            raise TruthError("%s/raw.png: code %d is above the %d-bit full scale %d" % (d, top, b, full))
        if shape is None:
            shape, bits, phase = raw.shape, b, ph
            total = np.zeros(shape, np.float64)
            maximum = raw.copy()
        elif raw.shape != shape or b != bits or ph != phase:
            raise TruthError("%s: %dx%d, %d bits, phase %d,%d differs from frame 00's %dx%d, %d bits, phase %d,%d"
                             % ((d, raw.shape[1], raw.shape[0], b) + ph + (shape[1], shape[0], bits) + phase))
        total += raw
        np.maximum(maximum, raw, out=maximum)
    return Capture(total / sess.frames_per_image, maximum, bits, phase, sess.frames_per_image)


# ---------------------------------------------------------------------------------------------
# Geometry


def _shift(a):
    return np.array([[1, 0, a], [0, 1, a], [0, 0, 1.0]])


def warp_to_sensor(image, h, shape, interpolation=cv2.INTER_LINEAR):
    """`image` (screen grid) sampled at every sensor pixel centre's preimage under screen ->
    sensor `h`, both in the centre convention: OpenCV indexes pixel centres at integers, so its
    matrix is T(-0.5) h T(+0.5). Zero where the preimage is off the image."""
    m = _shift(-0.5) @ np.asarray(h, np.float64) @ _shift(0.5)
    return cv2.warpPerspective(np.asarray(image, np.float32), m, (shape[1], shape[0]), flags=interpolation,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def sensor_grid(shape):
    y, x = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64)
    return x + 0.5, y + 0.5


def screen_mask(h, shape, screen_w, screen_h, edge_px):
    """bool [h, w]: the sensor pixel's preimage lies on the screen, eroded by edge_px pixels."""
    x, y = sensor_grid(shape)
    hi = np.linalg.inv(np.asarray(h, np.float64))
    den = hi[2, 0] * x + hi[2, 1] * y + hi[2, 2]
    u = (hi[0, 0] * x + hi[0, 1] * y + hi[0, 2]) / den
    v = (hi[1, 0] * x + hi[1, 1] * y + hi[1, 2]) / den
    centre = hi[2] @ (np.asarray(h, np.float64) @ [screen_w / 2, screen_h / 2, 1.0])
    inside = (u >= 0) & (u < screen_w) & (v >= 0) & (v < screen_h) & (np.sign(den) == np.sign(centre))
    if edge_px > 0:
        inside = cv2.erode(inside.astype(np.uint8), np.ones((2 * edge_px + 1,) * 2, np.uint8),
                           borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
    return inside


def local_range(img, radius=2):
    k = np.ones((2 * radius + 1,) * 2, np.uint8)
    return cv2.dilate(img, k) - cv2.erode(img, k)


def saturated_mask(maximum, bits, level):
    sat = (maximum.astype(np.float64) >= level * ((1 << bits) - 1)).astype(np.uint8)
    return cv2.dilate(sat, np.ones((3, 3), np.uint8)).astype(bool)


# ---------------------------------------------------------------------------------------------
# S0: the screen's response


@dataclass
class Response:
    knots: np.ndarray
    values: np.ndarray
    method: str
    pixels: int
    rms_residual: float      # of the fitted values (normalised units)

    def __call__(self, p):
        return np.interp(p, self.knots, self.values).astype(np.float32)


def _pav(y, w):
    """Pool adjacent violators: the non-decreasing sequence nearest y in weighted least squares."""
    vals, wts, counts = [], [], []
    for yi, wi in zip(y, w):
        vals.append(float(yi))
        wts.append(float(wi))
        counts.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            wsum = wts[-2] + wts[-1]
            v = (vals[-2] * wts[-2] + vals[-1] * wts[-1]) / wsum if wsum > 0 else 0.5 * (vals[-2] + vals[-1])
            c = counts[-2] + counts[-1]
            vals[-2:], wts[-2:], counts[-2:] = [v], [wsum], [c]
    return np.repeat(vals, counts)


FILTERS = (0, 45, 90, 135)
NOMINAL_FILTERS = np.array([[0.5, 0.0]] * 4)   # (a, b) per filter: g = 0.5 + a cos 2(A - theta) + b sin 2(A - theta)


@dataclass
class FitData:
    """One pose's 2x2 blocks for the response fit (at most max_blocks of them, drawn evenly)."""
    p: np.ndarray        # [n, 4] remapped shown value of each pixel of the block
    i: np.ndarray        # [n, 4] black-subtracted normalised raw value
    c: np.ndarray        # [n, 4] cos 2(A - theta), A the model AoLP, theta the nominal filter angle
    s: np.ndarray        # [n, 4] sin 2(A - theta)
    k: np.ndarray        # [n, 4] the filter's index in FILTERS


def fit_data(intensity, p, cos2a, sin2a, theta_deg, ok, max_blocks=100000, seed=0):
    h, w = p.shape
    h2, w2 = h // 2 * 2, w // 2 * 2

    def blocks(a):
        return np.asarray(a)[:h2, :w2].reshape(h2 // 2, 2, w2 // 2, 2).transpose(0, 2, 1, 3).reshape(-1, 4)

    okb = np.nonzero(blocks(ok).all(axis=1))[0]
    if len(okb) > max_blocks:
        okb = np.sort(np.random.default_rng(seed).choice(okb, max_blocks, replace=False))
    t = np.deg2rad(theta_deg)
    c2, s2 = np.cos(2 * t), np.sin(2 * t)
    c = cos2a * c2 + sin2a * s2
    sn = sin2a * c2 - cos2a * s2
    k = np.searchsorted(FILTERS, np.asarray(theta_deg).astype(int))
    return FitData(*(blocks(v)[okb].astype(np.float64) for v in (p, intensity, c, sn)), blocks(k)[okb])


def fit_response_blocks(fd, filters=NOMINAL_FILTERS, knots=48):
    """The response f (piecewise linear on `knots` knots over the pose's p range, then made
    monotone) with, per raw pixel, i ~= f(p) g, g = 0.5 + a_k cos 2(A - theta) + b_k sin 2(A - theta)
    (`filters` [4, 2] = (a_k, b_k) per filter; nominal filters: 0.5, 0, i.e. (1 + cos 2(A - theta))/2),
    fitted by least squares to the sums of the 2x2 blocks."""
    n = len(fd.p)
    if n < 4 * knots:
        raise TruthError("too few screen pixels (%d 2x2 blocks) to fit the screen's response" % n)
    lo, hi = float(fd.p.min()), float(fd.p.max())
    if not hi > lo + 1e-6:
        raise TruthError("the shown image is flat on the screen (p %.4f..%.4f): nothing to fit its response to" % (lo, hi))
    g = 0.5 + filters[fd.k, 0] * fd.c + filters[fd.k, 1] * fd.s
    tk = response_knots(fd.p, knots)
    knots = len(tk)
    k0, fr = _segment(fd.p, tk)
    x = np.zeros((n, knots))
    rows = np.repeat(np.arange(n)[:, None], 4, axis=1)
    np.add.at(x, (rows, k0), g * (1 - fr))
    np.add.at(x, (rows, k0 + 1), g * fr)
    y = fd.i.sum(axis=1)
    xtx = x.T @ x
    d2 = np.diff(np.eye(knots), 2, axis=0)
    lam = 1e-6 * np.trace(xtx) / knots
    c = np.linalg.solve(xtx + lam * d2.T @ d2, x.T @ y)
    c = _pav(c, np.diag(xtx) + lam)
    res = y - x @ c
    return Response(tk, c, "fit", int(4 * n), float(np.sqrt(np.mean(res * res)) / 4))


def fit_response(intensity, p, cos2a, sin2a, theta_deg, ok, knots=48, filters=NOMINAL_FILTERS):
    """fit_response_blocks on the 2x2 blocks of one capture whose four pixels are all `ok`."""
    return fit_response_blocks(fit_data(intensity, p, cos2a, sin2a, theta_deg, ok), filters, knots)


def fit_filters(fds, responses, ridge=1e-3):
    """(a_k, b_k) per filter [4, 2] given each pose's response: i - 0.5 f = f (a c + b s), least
    squares over every pose's pixels of that filter, a small ridge towards the nominal (0.5, 0)."""
    out = NOMINAL_FILTERS.copy()
    for k in range(4):
        xtx, xty = np.zeros((2, 2)), np.zeros(2)
        for fd, r in zip(fds, responses):
            sel = fd.k == k
            f = r(fd.p[sel]).astype(np.float64)
            x = np.stack([f * fd.c[sel], f * fd.s[sel]], axis=1)
            xtx += x.T @ x
            xty += x.T @ (fd.i[sel] - 0.5 * f)
        lam = ridge * max(np.trace(xtx), 1e-12)
        out[k] = np.linalg.solve(xtx + lam * np.eye(2), xty + lam * NOMINAL_FILTERS[k])
    return out


def response_knots(p, knots=48):
    """Knots over p's range: half uniform, half at p's quantiles (dense where the pixels are: a
    dark image's response is convex there, p^2.2, and a linear piece over a wide span would be
    off by ~1% of a dark pixel's value), closer than 1e-3 merged."""
    lo, hi = float(np.min(p)), float(np.max(p))
    t = np.concatenate([np.linspace(lo, hi, knots // 2 + 1), np.quantile(p, np.linspace(0, 1, knots - knots // 2))])
    t = np.unique(t)
    keep = np.concatenate([[True], np.diff(t) > 1e-3])
    t = t[keep]
    t[-1] = hi
    return t


def _segment(p, tk):
    k0 = np.clip(np.searchsorted(tk, p, side="right") - 1, 0, len(tk) - 2)
    fr = np.clip((p - tk[k0]) / (tk[k0 + 1] - tk[k0]), 0, 1)
    return k0, fr


def _basis(p, tk):
    k0, fr = _segment(p, tk)
    n = len(p)
    knots = len(tk)
    b = np.zeros((n, knots))
    b[np.arange(n), k0] += 1 - fr
    b[np.arange(n), k0 + 1] += fr
    return b


def fit_responses(fds, model_filters=True, iterations=20, pixels_per_pose=80000, knots=48, seed=0):
    """Each pose's response and the camera's filters (a_k, b_k) together, by Gauss-Newton on the
    per-pixel model i = f_pose(p) (0.5 + a_k cos 2(A - theta) + b_k sin 2(A - theta)): the filters'
    angle offsets and modulation (crosstalk, extinction) are one camera's, shared by all poses;
    the constant 0.5 fixes the scale. Per-pixel rows, since 2x2 sums cannot see one filter's
    offset. Starts from the nominal filters' block fit. Returns (responses, filters [4, 2]); with
    model_filters False, the nominal filters' block fit."""
    filters = NOMINAL_FILTERS.copy()
    responses = [fit_response_blocks(fd, filters, knots) for fd in fds]
    if not model_filters:
        return responses, filters
    rng = np.random.default_rng(seed)
    data = []
    for fd, r in zip(fds, responses):
        idx = np.arange(fd.p.size)
        if len(idx) > pixels_per_pose:
            idx = rng.choice(len(idx), pixels_per_pose, replace=False)
        p, i, c, sn, k = (v.ravel()[idx] for v in (fd.p, fd.i, fd.c, fd.s, fd.k))
        data.append((_basis(p, r.knots), i, c, sn, k))
    npose = len(fds)
    sizes = [len(r.knots) for r in responses]
    offs = np.concatenate([[0], np.cumsum(sizes)])
    nc = int(offs[-1])
    vals = [r.values.astype(np.float64).copy() for r in responses]
    fl = filters.ravel().copy()
    for _ in range(iterations):
        a = np.zeros((nc + 8, nc + 8))
        rhs = np.zeros(nc + 8)
        for q, (bm, i, c, sn, k) in enumerate(data):
            f = bm @ vals[q]
            g = 0.5 + fl[2 * k] * c + fl[2 * k + 1] * sn
            res = i - f * g
            jc = bm * g[:, None]
            jf = np.zeros((len(i), 8))
            jf[np.arange(len(i)), 2 * k] = f * c
            jf[np.arange(len(i)), 2 * k + 1] = f * sn
            sl = slice(offs[q], offs[q + 1])
            d2 = np.diff(np.eye(sizes[q]), 2, axis=0)
            a[sl, sl] += jc.T @ jc
            a[sl, nc:] += jc.T @ jf
            a[nc:, sl] += jf.T @ jc
            a[nc:, nc:] += jf.T @ jf
            rhs[sl] += jc.T @ res
            rhs[nc:] += jf.T @ res
            lam = 1e-6 * np.trace(a[sl, sl]) / sizes[q]
            a[sl, sl] += lam * d2.T @ d2
            rhs[sl] -= lam * d2.T @ d2 @ vals[q]
        lamf = 1e-9 * np.trace(a[nc:, nc:])
        a[nc:, nc:] += lamf * np.eye(8)
        step = np.linalg.solve(a, rhs)
        for q in range(npose):
            vals[q] += step[offs[q]:offs[q + 1]]
        fl += step[nc:]
        if float(np.abs(step[nc:]).max()) < 1e-7:
            break
    filters = fl.reshape(4, 2)
    out = []
    for q, (fd, r) in enumerate(zip(fds, responses)):
        v = _pav(vals[q], np.diag(a[offs[q]:offs[q + 1], offs[q]:offs[q + 1]]))
        bm, i, c, sn, k = data[q]
        res = i - (bm @ v) * (0.5 + filters[k, 0] * c + filters[k, 1] * sn)
        out.append(Response(r.knots, v, "fit", len(i), float(np.sqrt(np.mean(res * res)))))
    return out, filters


def filter_summary(filters):
    """{"0": {"offset_deg": .., "modulation": ..}, ...}: g = 0.5 (1 + m cos 2(A - theta - offset))."""
    out = {}
    for k, t in enumerate(FILTERS):
        a, b = filters[k]
        out[str(t)] = {"offset_deg": float(np.degrees(0.5 * np.arctan2(b, a))), "modulation": float(2 * np.hypot(a, b))}
    return out


def cdf_response(observed_s0, p, ok, levels=1001):
    """The paper's histogram matching: the map taking the remapped image's CDF on `ok` to the
    observed S0's."""
    q = np.linspace(0, 1, levels)
    pq = np.quantile(p[ok], q)
    sq = np.quantile(observed_s0[ok], q)
    pu, inv = np.unique(pq, return_inverse=True)
    su = np.bincount(inv, weights=sq) / np.bincount(inv)
    if len(pu) < 2:
        raise TruthError("the shown image is flat on the screen: nothing to match its histogram to")
    r = Response(pu, su, "cdf", int(ok.sum()), 0.0)
    e = r(p[ok]) - observed_s0[ok]
    r.rms_residual = float(np.sqrt(np.mean(e * e)))
    return r


# ---------------------------------------------------------------------------------------------
# Poses


@dataclass
class PoseResult:
    index: int
    name: str
    split: str = ""
    used: bool = False
    corners: int = 0
    reprojection_rms_px: float = float("nan")
    homography: list = None
    ecc_moved_px: float = None
    simulated_homography_error_px: float = None   # simulated sessions: the board corners' largest error
    problems: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    acquisition_problems: list = field(default_factory=list)
    alpha_pixels: int = 0
    alpha_rms_deg: float = float("nan")
    alpha_mean_deg: float = float("nan")
    mask_fraction: float = 0.0
    masked: dict = field(default_factory=dict)
    coverage: list = None
    response: dict = None
    seconds: float = 0.0


def _split(index, every):
    return "held-out" if every and index % every == every - 1 else "train"


def _normalised(cap, black):
    full = float((1 << cap.bits) - 1)
    return ((cap.mean - black.mean) / full).astype(np.float32)


def _alpha_samples(m, phase, remapped, ok, h, name, bright_fraction=0.25, flat=0.02):
    """alpha_fit.PoseSamples of the flat, well-lit screen pixels of one black-subtracted capture."""
    s0, aolp, _ = stokes.naive_s0_aolp_dolp(m, phase)
    level = np.percentile(s0[ok], 99) if ok.any() else 0.0
    sel = ok & (local_range(remapped) <= flat) & (s0 >= bright_fraction * level) & (remapped >= 0.2)
    ys, xs = np.nonzero(sel)
    ju, jv = alpha_fit.homography_jacobian(h, xs + 0.5, ys + 0.5)
    return alpha_fit.PoseSamples(name, ju, jv, aolp[ys, xs].astype(np.float64))


def _progress(text):
    print(text, flush=True)


def process(session_dir, out_dir, opts=None):
    """Runs lcd-truth; returns the report dict (also written as PAIRS/report.json)."""
    opts = opts or Options()
    opts.check()
    session_dir, out_dir = Path(session_dir), Path(out_dir)
    start = time.monotonic()
    try:
        sess = session_mod.load(session_dir)
    except session_mod.SessionError as e:
        raise TruthError(str(e)) from None
    where = session_mod.session_path(session_dir)
    try:
        spec = BoardSpec.from_dict(sess.board, where="%s: field 'board'" % where)
    except BoardError as e:
        raise TruthError(str(e)) from None
    if (spec.screen_width, spec.screen_height) != (sess.screen_width, sess.screen_height):
        raise TruthError("%s: the board is for a %dx%d screen, the session's screen is %dx%d"
                         % (where, spec.screen_width, spec.screen_height, sess.screen_width, sess.screen_height))
    if not sess.poses:
        raise TruthError("%s: no poses" % where)
    _prepare_output(out_dir, opts.overwrite)

    shown_board = _shown(session_dir, "shown/board.png", sess)
    results, geometry, samples = [], {}, []
    for pose in sorted(sess.poses, key=lambda p: p.index):
        t0 = time.monotonic()
        r = PoseResult(index=pose.index, name=pose.dir_name, split=_split(pose.index, opts.held_out_every),
                       acquisition_problems=list(pose.problems))
        results.append(r)
        if pose.problems and not opts.include_flagged:
            r.problems.append("the acquisition flagged it: %s (--include-flagged uses it anyway)"
                              % "; ".join(pose.problems))
            _progress("%s: skipped, %s" % (r.name, r.problems[-1]))
            continue
        black = read_capture_set(session_dir, sess, pose, "black")
        board = read_capture_set(session_dir, sess, pose, "board")
        _same_camera(board, black, session_dir, pose)
        mb = _normalised(board, black)
        s0b, _, _ = stokes.naive_s0_aolp_dolp(mb, board.phase)
        det = detect_board(s0b, spec)
        if det is None:
            r.problems.append("board not detected: fewer than 8 ChArUco corners found in the naive S0 of "
                              "board - black (%s)" % session_mod.capture_dir(session_dir, pose.index, "board", 0))
            _progress("%s: board NOT detected; pose not used" % r.name)
            continue
        r.corners, r.reprojection_rms_px = det.corner_count, det.reprojection_rms_px
        if det.reprojection_rms_px > opts.max_reprojection_px:
            r.problems.append("board fit RMS reprojection error %.2f px exceeds --max-reprojection-px %.2f"
                              % (det.reprojection_rms_px, opts.max_reprojection_px))
            _progress("%s: %s; pose not used" % (r.name, r.problems[-1]))
            continue
        if opts.refine:
            h2, moved = refine_homography(s0b, shown_board, spec, det.homography)
            r.ecc_moved_px = moved
            if moved is None:
                r.warnings.append("the ECC refinement of the board homography failed or moved a corner by more than "
                                  "2 px; the corner homography is used")
            det.homography = h2
        r.homography = [float(v) for v in det.homography.ravel()]
        if pose.simulated_homography is not None:
            hs = np.asarray(pose.simulated_homography, np.float64).reshape(3, 3)
            c = spec.corner_screen_points()
            r.simulated_homography_error_px = float(np.max(np.linalg.norm(
                apply_homography(det.homography, c) - apply_homography(hs, c), axis=1)))
        image = read_capture_set(session_dir, sess, pose, "image")
        _same_camera(image, black, session_dir, pose)
        shape = image.mean.shape
        h = det.homography
        ok = screen_mask(h, shape, sess.screen_width, sess.screen_height, opts.edge_px)
        ok &= ~saturated_mask(image.maximum, image.bits, opts.saturation)
        ok_board = ok & ~saturated_mask(board.maximum, board.bits, opts.saturation)
        if opts.alpha_deg is None:
            shown = _shown(session_dir, pose.image, sess)
            ps = [_alpha_samples(_normalised(image, black), image.phase, warp_to_sensor(shown, h, shape), ok, h, r.name),
                  _alpha_samples(mb, board.phase, warp_to_sensor(shown_board, h, shape), ok_board, h, r.name)]
            s = alpha_fit.PoseSamples(r.name, np.concatenate([q.ju for q in ps]), np.concatenate([q.jv for q in ps]),
                                      np.concatenate([q.aolp for q in ps]))
            r.alpha_pixels = len(s.aolp)
            samples.append(s)
        geometry[pose.index] = det
        r.seconds = time.monotonic() - t0
        _progress("%s: board %d corners, reprojection RMS %.3f px, ECC refinement moved it %s%s"
                  % (r.name, det.corner_count, det.reprojection_rms_px,
                     "%.3f px" % r.ecc_moved_px if r.ecc_moved_px is not None else "(not refined)",
                     ", %d pixels for alpha" % r.alpha_pixels if opts.alpha_deg is None else ""))

    if not geometry:
        raise TruthError("no pose is usable: %s" % "; ".join("%s: %s" % (r.name, ", ".join(r.problems))
                                                            for r in results))
    fit = None
    if opts.alpha_deg is None:
        try:
            fit = alpha_fit.fit_alpha(samples, outlier_deg=3.0)
        except ValueError as e:
            raise TruthError("%s (--alpha-deg gives alpha instead)" % e) from None
        alpha = fit.alpha_deg
        _progress("alpha %.3f deg: RMS residual %.3f deg over %d pixels of %d poses"
                  % (alpha, fit.rms_deg, fit.pixels, len(samples)))
        for r in results:
            if r.name in fit.per_pose_rms_deg:
                r.alpha_rms_deg = fit.per_pose_rms_deg[r.name]
                r.alpha_mean_deg = fit.per_pose_mean_deg[r.name]
    else:
        alpha = float(opts.alpha_deg) % 180.0
        _progress("alpha %.3f deg (given)" % alpha)

    used_poses = [p for p in sorted(sess.poses, key=lambda p: p.index) if p.index in geometry]
    responses, filters = {}, None
    if opts.s0_matching == "fit":
        fds = []
        for pose in used_poses:
            q = _pose_planes(session_dir, sess, pose, geometry[pose.index], alpha, opts)
            fds.append(fit_data(q["m"], q["remapped"], q["cos2a"], q["sin2a"], q["theta"], q["ok"], seed=pose.index))
        rs, filters = fit_responses(fds, model_filters=opts.model_filters)
        responses = {pose.index: r for pose, r in zip(used_poses, rs)}
        fs = filter_summary(filters)
        _progress("filters (fitted with the responses): %s" % ", ".join(
            "%s deg: offset %+.3f deg, modulation %.4f" % (k, v["offset_deg"], v["modulation"]) for k, v in fs.items()))
    pictures = {}
    for pose in used_poses:
        r = next(q for q in results if q.index == pose.index)
        t0 = time.monotonic()
        pic = _write_pose(session_dir, out_dir, sess, pose, geometry[pose.index], alpha, opts, r,
                          responses.get(pose.index))
        if opts.pictures:
            pictures[r.name] = pic
        r.seconds += time.monotonic() - t0
        _progress("%s: %s, mask %.1f%% of the sensor, S0 response %s (RMS residual %.4f)"
                  % (r.name, r.split, 100 * r.mask_fraction, r.response["method"], r.response["rms_residual"]))

    rep = report_mod.build(session_dir, sess, spec, alpha, fit, opts, results, time.monotonic() - start)
    rep["filters"] = filter_summary(filters) if filters is not None else None
    rep["filters_fitted"] = bool(filters is not None and opts.model_filters)
    rep["s0_matching"] = {"method": opts.s0_matching, "why": S0_MATCHING_WHY[opts.s0_matching]}
    report_mod.write(out_dir, rep, pictures, fit)
    used = sum(r.used for r in results)
    _progress("wrote %d poses (%d train, %d held-out) to %s; %d not used (report.json says why)"
              % (used, sum(r.used and r.split == "train" for r in results),
                 sum(r.used and r.split == "held-out" for r in results), out_dir, len(results) - used))
    return rep


def _shown(session_dir, rel, sess):
    path = Path(session_dir) / rel
    try:
        img = session_mod.read_image(path)
    except session_mod.SessionError as e:
        raise TruthError(str(e)) from None
    if img.shape != (sess.screen_height, sess.screen_width):
        raise TruthError("%s: %dx%d, the session's screen is %dx%d" % (path, img.shape[1], img.shape[0],
                                                                      sess.screen_width, sess.screen_height))
    return img


def _same_camera(a, b, session_dir, pose):
    if a.mean.shape != b.mean.shape or a.bits != b.bits or a.phase != b.phase:
        raise TruthError("%s/%s: the board/image capture (%dx%d, %d bits, phase %d,%d) differs from the black "
                         "capture (%dx%d, %d bits, phase %d,%d)"
                         % ((session_dir, pose.dir_name, a.mean.shape[1], a.mean.shape[0], a.bits) + a.phase
                            + (b.mean.shape[1], b.mean.shape[0], b.bits) + b.phase))


def _prepare_output(out_dir, overwrite):
    if out_dir.exists() and not out_dir.is_dir():
        raise TruthError("%s exists and is not a directory" % out_dir)
    if out_dir.is_dir() and any(out_dir.iterdir()):
        if not overwrite:
            raise TruthError("%s exists and is not empty (--overwrite replaces an earlier lcd-truth output)" % out_dir)
        for split in SPLITS:
            d = out_dir / split
            if not d.is_dir():
                continue
            for p in d.iterdir():
                if not (p.is_dir() and p.name.startswith("pose-")):
                    continue
                names = {q.name for q in p.iterdir()}
                if not names <= set(PAIR_FILES):
                    raise TruthError("%s holds files lcd-truth does not write (%s); not replacing it"
                                     % (p, ", ".join(sorted(names - set(PAIR_FILES)))))
                shutil.rmtree(p)
        pictures = out_dir / "report"
        if pictures.is_dir():
            for p in pictures.iterdir():
                if p.is_file() and p.suffix == ".png":
                    p.unlink()
    out_dir.mkdir(parents=True, exist_ok=True)


def _pose_planes(session_dir, sess, pose, det, alpha, opts):
    """The planes of one pose that do not depend on the screen's response."""
    black = read_capture_set(session_dir, sess, pose, "black")
    image = read_capture_set(session_dir, sess, pose, "image")
    shape, phase = image.mean.shape, image.phase
    h = det.homography
    m = _normalised(image, black)
    remapped = warp_to_sensor(_shown(session_dir, pose.image, sess), h, shape)
    on_screen = screen_mask(h, shape, sess.screen_width, sess.screen_height, 0)
    inside = screen_mask(h, shape, sess.screen_width, sess.screen_height, opts.edge_px)
    saturated = saturated_mask(image.maximum, image.bits, opts.saturation)
    x, y = sensor_grid(shape)
    ju, jv = alpha_fit.homography_jacobian(h, x, y)
    cos2a, sin2a = alpha_fit.model_cos_sin_2a(alpha, ju, jv)
    return dict(image=image, m=m, remapped=remapped, on_screen=on_screen, inside=inside, saturated=saturated,
                ok=inside & ~saturated, aolp=alpha_fit.model_aolp(alpha, ju, jv).astype(np.float32),
                cos2a=cos2a, sin2a=sin2a, theta=filter_angles(shape, phase))


def _write_pose(session_dir, out_dir, sess, pose, det, alpha, opts, r, resp=None):
    """Writes one pose's pair with the response `resp` (None: --s0-matching cdf, matched here)."""
    q = _pose_planes(session_dir, sess, pose, det, alpha, opts)
    image, m, remapped, on_screen, inside, saturated, ok, aolp = (
        q[k] for k in ("image", "m", "remapped", "on_screen", "inside", "saturated", "ok", "aolp"))
    bits, phase = image.bits, image.phase
    s0_obs, _, _ = stokes.naive_s0_aolp_dolp(m, phase)
    if resp is None:
        resp = cdf_response(s0_obs, remapped, ok)
    truth_s0 = np.where(on_screen, resp(remapped), 0).astype(np.float32)
    dark = truth_s0 < opts.dark
    mask = ok & ~dark
    truth_aolp = np.where(on_screen, aolp, 0).astype(np.float32)
    truth_dolp = mask.astype(np.float32)

    d = out_dir / r.split / r.name
    d.mkdir(parents=True, exist_ok=True)
    for name, plane in (("mosaic.tiff", np.clip(m, 0, None)), ("truth_s0.tiff", truth_s0),
                        ("truth_aolp.tiff", truth_aolp), ("truth_dolp.tiff", truth_dolp)):
        if not cv2.imwrite(str(d / name), np.ascontiguousarray(plane, np.float32)):
            raise TruthError("cannot write %s" % (d / name))
    if not cv2.imwrite(str(d / "mask.png"), (mask * 255).astype(np.uint8)):
        raise TruthError("cannot write %s" % (d / "mask.png"))
    meta = {"bits": bits, "phase": "%d,%d" % phase, "source": "lcd-truth", "session": str(session_dir),
            "pose": pose.index, "split": r.split, "image": pose.image, "alpha_deg": alpha,
            "homography": r.homography, "reprojection_rms_px": r.reprojection_rms_px,
            "board_corners": r.corners, "s0_matching": resp.method, "frames_per_image": image.frames}
    (d / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")

    n = float(mask.size)
    r.used = True
    r.mask_fraction = float(mask.sum() / n)
    r.masked = {"outside_screen": float((~on_screen).sum() / n),
                "screen_edge": float((on_screen & ~inside).sum() / n),
                "saturated": float((inside & saturated).sum() / n),
                "too_dark": float((ok & dark).sum() / n)}
    r.coverage = report_mod.coverage(truth_aolp, mask)
    r.response = {"method": resp.method, "pixels": resp.pixels, "rms_residual": resp.rms_residual,
                  "knots": [float(v) for v in resp.knots[::max(1, len(resp.knots) // 16)]],
                  "values": [float(v) for v in resp.values[::max(1, len(resp.values) // 16)]]}
    if r.mask_fraction < 0.01:
        r.problems.append("only %.2f%% of the sensor has ground truth" % (100 * r.mask_fraction))
    return report_mod.pose_picture(s0_obs, truth_s0, truth_aolp, mask, r)


def run(args):
    opts = Options(held_out_every=args.held_out_every, edge_px=args.edge_px, saturation=args.saturation,
                   dark=args.dark, s0_matching=args.s0_matching, alpha_deg=args.alpha_deg,
                   max_reprojection_px=args.max_reprojection_px, include_flagged=args.include_flagged,
                   overwrite=args.overwrite, pictures=not args.no_pictures, refine=not args.no_refine,
                   model_filters=not args.nominal_filters)
    try:
        process(args.session, args.output, opts)
    except TruthError as e:
        print("lcd-truth: %s" % e, file=sys.stderr)
        raise SystemExit(1)
