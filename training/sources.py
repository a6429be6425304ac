"""Intensity sources for the synthetic data: free-licensed photographs that Debian ships,
and procedural images. The photos are read in place from the installed packages and never
copied into the repository.

Photo sets (licences from /usr/share/doc/<package>/copyright):
  - mate-backgrounds, nature/*.jpg: 12 photographs, GPL-2+.
  - lomiri-wallpapers (lomiri-wallpapers-16.04, -20.04), /usr/share/backgrounds/*.jpg:
    19 photographs and artworks, CC-BY-4.0, CC-BY-SA-3.0, CC-BY-SA-4.0 and CC0-1.0.

Held-out split by source image: a photo belongs to the held-out set when the SHA-1 of its
file name (not its path) is 0 modulo 3; the split does not depend on which other photos
are installed. Procedural images are split by seed stream (see synthetic.py).
"""
import glob
import hashlib
import os
from dataclasses import dataclass

import cv2
import numpy as np

PHOTO_SETS = (
    ("mate-backgrounds", "/usr/share/backgrounds/mate/nature/*.jpg", "GPL-2+"),
    ("lomiri-wallpapers", "/usr/share/backgrounds/*.jpg", "CC-BY-4.0 / CC-BY-SA-3.0 / CC-BY-SA-4.0 / CC0-1.0"),
)
# Longest side of a photo after loading: big enough for crops at several scales.
PHOTO_LONG_SIDE = 1024


def is_held_out(name):
    return int(hashlib.sha1(os.path.basename(name).encode()).hexdigest()[:8], 16) % 3 == 0


@dataclass
class Photo:
    name: str      # file name
    package: str
    licence: str
    pixels: np.ndarray  # float32 luminance in [0, 1], still in the photo's (sRGB) encoding


def photo_paths(split):
    """[(path, package, licence)] of the installed photos of split 'train' | 'held_out' | 'all'."""
    out = []
    for package, pattern, licence in PHOTO_SETS:
        for p in sorted(glob.glob(os.environ.get("POLAR_PHOTO_GLOB_" + package.replace("-", "_").upper(), pattern))):
            held = is_held_out(p)
            if split == "all" or (split == "held_out") == held:
                out.append((p, package, licence))
    return out


def _cache_path(path):
    """Where the decoded, downscaled luminance of a photo is cached ($POLAR_TRAINING_CACHE,
    default ~/.cache/polard-training; set it to "off" to disable)."""
    root = os.environ.get("POLAR_TRAINING_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "polard-training"))
    if root == "off":
        return None
    st = os.stat(path)
    key = hashlib.sha1(("%s|%d|%d|%d" % (path, st.st_size, int(st.st_mtime), PHOTO_LONG_SIDE)).encode()).hexdigest()
    return os.path.join(root, "photos", key[:16] + ".npy")


def load_photo(path, package, licence):
    cache = _cache_path(path)
    if cache and os.path.isfile(cache):
        return Photo(os.path.basename(path), package, licence, np.load(cache).astype(np.float32) / 255.0)
    # Decoding at a reduced size (libjpeg's DCT scaling) is much faster for large photos.
    img = None
    for flag in (cv2.IMREAD_REDUCED_GRAYSCALE_4, cv2.IMREAD_REDUCED_GRAYSCALE_2, cv2.IMREAD_GRAYSCALE):
        img = cv2.imread(path, flag)
        if img is None:
            raise OSError("cannot read photo %s" % path)
        if max(img.shape) >= PHOTO_LONG_SIDE:
            break
    h, w = img.shape
    scale = PHOTO_LONG_SIDE / max(h, w)
    if scale < 1:
        img = cv2.resize(img, (max(int(w * scale), 1), max(int(h * scale), 1)), interpolation=cv2.INTER_AREA)
    if cache:
        try:
            os.makedirs(os.path.dirname(cache), exist_ok=True)
            tmp = cache + ".%d.tmp.npy" % os.getpid()
            np.save(tmp, img)
            os.replace(tmp, cache)
        except OSError:
            pass  # the cache is an optimisation only
    return Photo(os.path.basename(path), package, licence, img.astype(np.float32) / 255.0)


_photo_cache = {}


def load_photos(split):
    """The photos of a split, loaded once per process."""
    if split not in _photo_cache:
        _photo_cache[split] = [load_photo(*p) for p in photo_paths(split)]
    return _photo_cache[split]


# ---------------------------------------------------------------------------------------
# Procedural images. Each returns float32 in [0, 1] and, where it has one, the region label
# map whose edges a correlated polarisation field can follow.

def dead_leaves(rng, size, rmin=1.5, rmax=None, count=None):
    """Occluding discs and rotated rectangles with power-law radii (the dead-leaves model),
    each leaf with its own grey level and a mild gradient. Returns (image, labels); label 0
    is the background, leaf i has label i + 1 (later leaves occlude earlier ones)."""
    h, w = size
    rmax = rmax or max(h, w) * 0.45
    count = count or int(rng.integers(150, 500))
    # radius density ~ r^-3 between rmin and rmax (inverse CDF)
    radii = (rmin ** -2 - rng.uniform(0, 1, count) * (rmin ** -2 - rmax ** -2)) ** -0.5
    cx = rng.uniform(-radii, w + radii)
    cy = rng.uniform(-radii, h + radii)
    is_disc = rng.uniform(0, 1, count) < 0.7
    angle = rng.uniform(0, np.pi, count)
    aspect = rng.uniform(0.2, 1.0, count)
    labels = np.zeros((h, w), np.int32)
    shift = 4  # sub-pixel precision of the drawing, 1/16 pixel
    one = 1 << shift
    for i in range(count):
        if is_disc[i]:
            cv2.circle(labels, (int(cx[i] * one), int(cy[i] * one)), int(radii[i] * one), i + 1, -1, cv2.LINE_8, shift)
        else:
            c, s_ = np.cos(angle[i]), np.sin(angle[i])
            a, b = radii[i], radii[i] * aspect[i]
            corners = np.array([[cx[i] + sa * a * c - sb * b * s_, cy[i] + sa * a * s_ + sb * b * c]
                                for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
            cv2.fillConvexPoly(labels, (corners * one).astype(np.int32), i + 1, cv2.LINE_8, shift)
    value = np.concatenate([[rng.uniform(0, 1)], rng.uniform(0, 1, count)]).astype(np.float32)
    gx = np.concatenate([[0.0], rng.normal(0, 0.3, count) / np.maximum(radii, 1)]).astype(np.float32)
    gy = np.concatenate([[0.0], rng.normal(0, 0.3, count) / np.maximum(radii, 1)]).astype(np.float32)
    ox = np.concatenate([[0.0], cx]).astype(np.float32)
    oy = np.concatenate([[0.0], cy]).astype(np.float32)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = value[labels] + gx[labels] * (xx - ox[labels]) + gy[labels] * (yy - oy[labels])
    return np.clip(img, 0, 1).astype(np.float32), labels


def smooth_field(rng, size, cells=None, order=cv2.INTER_CUBIC):
    """A smooth random field in about [-1, 1]: Gaussian noise on a coarse grid, upsampled."""
    h, w = size
    cells = cells or int(rng.integers(2, 12))
    gh, gw = max(2, int(round(cells * h / max(h, w)))) + 3, max(2, int(round(cells * w / max(h, w)))) + 3
    g = rng.normal(0, 1, (gh, gw)).astype(np.float32)
    big = cv2.resize(g, (w * gw // (gw - 3), h * gh // (gh - 3)), interpolation=order)
    oy, ox = (big.shape[0] - h) // 2, (big.shape[1] - w) // 2
    return big[oy:oy + h, ox:ox + w]


def gratings(rng, size):
    """Sums of oriented sinusoids up to near the mosaic's Nyquist frequency, with a few
    sharp half-plane edges and smooth shading: the aliasing-prone structure of man-made
    scenes."""
    h, w = size
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = 0.5 + 0.25 * smooth_field(rng, size, cells=3)
    for _ in range(int(rng.integers(1, 4))):
        f = rng.uniform(0.01, 0.45)  # cycles per pixel
        t = rng.uniform(0, np.pi)
        phase = rng.uniform(0, 2 * np.pi)
        env = np.clip(0.5 + smooth_field(rng, size, cells=2), 0, 1)
        img += rng.uniform(0.05, 0.3) * env * np.sin(2 * np.pi * f * (xx * np.cos(t) + yy * np.sin(t)) + phase)
    for _ in range(int(rng.integers(0, 4))):
        t = rng.uniform(0, 2 * np.pi)
        c = rng.uniform(0, max(h, w))
        img += rng.uniform(-0.3, 0.3) * ((xx * np.cos(t) + yy * np.sin(t)) > c)
    img -= img.min()
    return img / max(img.max(), 1e-6)


def photo_crop(rng, photos, size):
    """A random crop of a random photo at a random scale (1x to 4x downsampling), randomly
    flipped/rotated; returns (image, photo name)."""
    h, w = size
    p = photos[int(rng.integers(len(photos)))]
    ph, pw = p.pixels.shape
    max_scale = min(4.0, ph / h, pw / w)
    scale = float(np.exp(rng.uniform(0, np.log(max(max_scale, 1.0)))))
    ch, cw = min(int(round(h * scale)), ph), min(int(round(w * scale)), pw)
    y0, x0 = int(rng.integers(0, ph - ch + 1)), int(rng.integers(0, pw - cw + 1))
    crop = p.pixels[y0:y0 + ch, x0:x0 + cw]
    if (ch, cw) != (h, w):
        crop = cv2.resize(crop, (w, h), interpolation=cv2.INTER_AREA)
    k = int(rng.integers(4))
    if h == w and k:
        crop = np.rot90(crop, k)
    if rng.uniform() < 0.5:
        crop = crop[:, ::-1]
    return np.ascontiguousarray(crop, dtype=np.float32), p.name
