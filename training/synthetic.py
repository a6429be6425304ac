"""Synthetic training and evaluation samples: S0 from photos or procedural images, AoLP
and DoLP fields (smooth, piecewise, or with edges that follow the intensity's edges), the
IMX250MZR mosaic, shot and read noise, 8/12-bit quantisation.

Conventions (docs/architecture.md, "Units"): mosaic values in [0, 1] of full scale; S0 = I0 + I90 so
up to 2; I_theta = 0.5 * S0 * (1 + DoLP * cos(2 (AoLP - theta))); AoLP in [-pi/2, pi/2).
Sensor row 0 = 90 45, row 1 = 135 0; a mosaic in phase (dx, dy) has at pixel (x, y) the
sensor filter at ((x + dx) & 1, (y + dy) & 1).

Every sample is a pure function of (split, seed, index): training is reproducible and
resumable without saving generator state, and the held-out split uses other photos
(sources.is_held_out) and another seed stream, so it never sees a training image.
"""
from dataclasses import dataclass

import cv2
import numpy as np

from . import sources

SENSOR_CELL = {(0, 0): 90, (1, 0): 45, (0, 1): 135, (1, 1): 0}
SPLIT_STREAM = {"train": 0x7A11, "held_out": 0x4E1D}


@dataclass
class Sample:
    mosaic: np.ndarray  # H x W float32, normalised, noisy and quantised
    s0: np.ndarray      # H x W float32, noise-free truth
    aolp: np.ndarray
    dolp: np.ndarray
    source: str         # where the intensity came from
    bits: int           # 8, 12, or 0 (not quantised)
    full_well: float = 0.0   # electrons at full scale of the noise drawn; 0: noiseless
    read_noise: float = 0.0  # read noise drawn, electrons


def filter_angles(shape, phase=(0, 0)):
    """Polariser angle (degrees) of every pixel of a mosaic of `shape` in `phase`."""
    h, w = shape
    dx, dy = phase
    a = np.empty((h, w), np.float32)
    for y in (0, 1):
        for x in (0, 1):
            a[y::2, x::2] = SENSOR_CELL[((x + dx) & 1, (y + dy) & 1)]
    return a


def intensities(s0, aolp, dolp, theta_deg):
    """I_theta for a polariser at theta (degrees, scalar or array)."""
    return 0.5 * s0 * (1.0 + dolp * np.cos(2.0 * (aolp - np.deg2rad(theta_deg))))


def mosaic_from_stokes(s0, aolp, dolp, phase=(0, 0)):
    return intensities(s0, aolp, dolp, filter_angles(s0.shape, phase)).astype(np.float32)


def wrap_aolp(a):
    return ((a + np.pi / 2) % np.pi - np.pi / 2).astype(np.float32)


def add_noise_and_quantise(rng, mosaic, noise=True, bits=None):
    """Shot noise (Gaussian approximation, full well 1.5k-20k e-) and read noise (1-5 e-),
    then clipping to [0, 1] and quantisation to 8 or 12 bits (or none: bits 0). Returns
    (mosaic, bits, (full well, read noise) in electrons or None when noiseless): the noise
    model polard's AoLP sigma needs (docs/confidence.md)."""
    m = mosaic
    drawn = None
    if noise:
        full_well = float(np.exp(rng.uniform(np.log(1500), np.log(20000))))
        read_electrons = float(rng.uniform(1, 5))
        read = read_electrons / full_well
        drawn = (full_well, read_electrons)
        m = m + np.sqrt(np.maximum(m, 0) / full_well + read * read) * rng.standard_normal(m.shape).astype(np.float32)
    m = np.clip(m, 0, 1)
    if bits is None:
        bits = int(rng.choice([8, 12, 0], p=[0.45, 0.45, 0.10]))
    if bits:
        levels = float((1 << bits) - 1)
        m = np.round(m * levels) / levels
    return m.astype(np.float32), bits, drawn


def _region_values(rng, labels, low, high):
    n = int(labels.max()) + 1
    return rng.uniform(low, high, n).astype(np.float32)[labels]


def _photo_regions(rng, image):
    """Region labels that follow a photo's edges: the smoothed image quantised to k levels."""
    k = int(rng.integers(2, 7))
    sm = cv2.GaussianBlur(image, (0, 0), rng.uniform(0.5, 2.0))
    edges = np.quantile(sm, np.linspace(0, 1, k + 1)[1:-1])
    return np.digitize(sm, edges).astype(np.int32)


def polarisation_fields(rng, size, labels=None):
    """(AoLP, DoLP) of one sample. Kinds: smooth fields; piecewise-constant regions from an
    independent dead-leaves partition; regions that follow the intensity (`labels`); each
    optionally with a smooth variation on top, and occasionally an unpolarised scene."""
    kind = rng.choice(["smooth", "pieces", "follow"], p=[0.35, 0.3, 0.35] if labels is not None else [0.5, 0.5, 0])
    aolp_span = rng.uniform(0.2, 3.0)
    if kind == "smooth":
        aolp = rng.uniform(-np.pi, np.pi) + aolp_span * smooth_angle(rng, size)
        dolp = smooth_unit(rng, size)
    else:
        regions = labels if kind == "follow" else sources.dead_leaves(rng, size, rmin=4, count=int(rng.integers(20, 120)))[1]
        aolp = _region_values(rng, regions, -np.pi / 2, np.pi / 2)
        dolp = _region_values(rng, regions, 0, 1) ** rng.uniform(0.7, 2.0)
        if rng.uniform() < 0.5:
            aolp = aolp + rng.uniform(0.05, 0.6) * smooth_angle(rng, size)
            dolp = dolp * (0.6 + 0.4 * smooth_unit(rng, size))
    dolp = dolp * rng.uniform(0.3, 1.0) if rng.uniform() < 0.9 else dolp * rng.uniform(0, 0.05)
    return wrap_aolp(aolp), np.clip(dolp, 0, 1).astype(np.float32)


def smooth_angle(rng, size):
    return sources.smooth_field(rng, size, cells=int(rng.integers(1, 8)))


def smooth_unit(rng, size):
    f = sources.smooth_field(rng, size, cells=int(rng.integers(1, 8)))
    return np.clip(0.5 + 0.5 * f / max(np.abs(f).max(), 1e-6), 0, 1).astype(np.float32)


def _rng(split, seed, index):
    return np.random.default_rng([SPLIT_STREAM[split], seed, index])


def make_sample(split, seed, index, size=(128, 128), phase=(0, 0), photos=None, noise=None, bits=None,
                kinds=("photo", "leaves", "gratings"), kind_p=(0.6, 0.25, 0.15), peak_range=None):
    """One sample of `split` ('train' | 'held_out'). `photos` defaults to the split's photos;
    with none installed, procedural images only. The brightest I_theta of the sample lands
    at a `peak` of full scale: by default 35% in [0.85, 1] and the rest log-uniform in
    [0.05, 1] (training sees dim scenes too); `peak_range` = (lo, hi) draws it uniformly."""
    rng = _rng(split, seed, index)
    photos = sources.load_photos(split) if photos is None else photos
    p = np.array([kp if (k != "photo" or photos) else 0 for k, kp in zip(kinds, kind_p)], float)
    kind = kinds[int(rng.choice(len(kinds), p=p / p.sum()))]
    labels = None
    if kind == "photo":
        image, name = sources.photo_crop(rng, photos, size)
        image = image ** rng.uniform(1.0, 2.4)  # roughly linearise the photo's encoding, variably
        labels = _photo_regions(rng, image)
        source = "photo:" + name
    elif kind == "leaves":
        image, labels = sources.dead_leaves(rng, size)
        source = "dead-leaves"
    else:
        image = sources.gratings(rng, size)
        source = "gratings"
    # Contrast and level of the scene, then exposure: the brightest I_theta of the tile
    # lands at `peak` of full scale (often near 1, so S0 reaches up to 2).
    image = rng.uniform(0.0, 0.3) + rng.uniform(0.3, 1.0) * image
    aolp, dolp = polarisation_fields(rng, size, labels)
    i_max = 0.5 * image * (1 + dolp)
    if peak_range is not None:
        peak = rng.uniform(*peak_range)
    else:
        peak = rng.uniform(0.85, 1.0) if rng.uniform() < 0.35 else float(np.exp(rng.uniform(np.log(0.05), 0)))
    s0 = (image * (peak / max(float(i_max.max()), 1e-6))).astype(np.float32)
    clean = mosaic_from_stokes(s0, aolp, dolp, phase)
    if noise is None:
        noise = rng.uniform() < 0.85
    mosaic, bits, drawn = add_noise_and_quantise(rng, clean, noise=noise, bits=bits)
    full_well, read_noise = drawn or (0.0, 0.0)
    return Sample(mosaic, s0, aolp, dolp, source, bits, full_well, read_noise)


def make_batch(split, seed, start, count, size=(128, 128), photos=None):
    """Samples start .. start+count-1 stacked: dict of float32 arrays (count, 1, H, W)."""
    samples = [make_sample(split, seed, start + i, size, photos=photos) for i in range(count)]
    return {k: np.stack([getattr(s, k) for s in samples])[:, None] for k in ("mosaic", "s0", "aolp", "dolp")}
