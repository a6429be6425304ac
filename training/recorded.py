"""Recorded training data for fine-tuning a model to one camera.

Layout: a directory with one sub-directory per recorded frame, each holding
  mosaic.png | mosaic.tiff   the raw mosaic: 8/16-bit PNG or TIFF, or 32-bit float TIFF
                             (normalised), as `polarctl demosaic --input` reads it
  truth_s0.tiff              S0 = I0 + I90 in normalised units (32-bit float)
  truth_aolp.tiff            AoLP in radians, [-pi/2, pi/2)
  truth_dolp.tiff            optional: DoLP; where below the DoLP floor the angle is not trained
  mask.png                   optional: 8-bit grey, same size; 255 = the pixel has ground truth,
                             0 = it has none (e.g. outside an LCD screen); any other value is refused
  meta.json                  optional: {"bits": 12, "phase": "90-45/135-0" or "dx,dy"}
which is the layout polar-synth writes and `polarctl demosaic --truth-dir` reads. Without
meta.json a 16-bit file is taken as full 16-bit scale and the phase as the sensor's own
(90-45/135-0).

Or a polard recording REC.h5 (`polarctl record -o REC.h5`, docs/recording.md), read through
the polard package (client/python, polard.recording): each complete frame is one training
frame, its sensor codes normalised by the file's pixel_bits, its phase from its /frames row,
and the ground truth from the planes truth_s0, truth_aolp and optionally truth_dolp
(/planes/<name>, float32 [N, H, W], the units above; docs/training.md shows how to add them),
and optionally the plane truth_mask (float32, 1 = ground truth, 0 = none; nothing else).

A mask takes its pixels out of training (loss.pfadn_loss's `mask`) and out of the validation
figures; training crops are drawn where the mask has valid pixels (RecordedDataset.batch). A
frame without a mask is trained everywhere.

Frames are split into training and validation by a hash of the frame's name (the directory
name; REC#000012 for frame 12 of REC.h5): val_fraction of them for validation, at least one
of each when there are two or more.
"""
import hashlib
import json
import math
import os
import sys
from collections import OrderedDict
from pathlib import Path

import cv2
import numpy as np

from .image_header import DEFAULT_MAX_PIXELS, ImageHeaderError, check_image_file
from .synthetic import SENSOR_CELL

MAX_META_BYTES = 64 << 10
RECORDING_SUFFIXES = (".h5", ".hdf5")
TRUTH_PLANES = ("truth_s0", "truth_aolp")  # and optionally truth_dolp, truth_mask
MASK_PLANE = "truth_mask"
MASK_FILE = "mask.png"
# A training crop is drawn among those with at least this share of valid (mask) pixels; where a
# frame has no such crop, among those with at least half the valid pixels of its best crop.
CROP_MIN_VALID = 0.5


class RecordedDataError(Exception):
    pass


def parse_phase(text):
    """'dx,dy' or a top-left cell such as '90-45/135-0' -> (dx, dy)."""
    text = str(text).strip()
    if "," in text:
        try:
            dx, dy = (int(t) for t in text.split(","))
        except ValueError:
            raise RecordedDataError("phase '%s': 'dx,dy' with dx, dy 0 or 1" % text)
        if dx not in (0, 1) or dy not in (0, 1):
            raise RecordedDataError("phase '%s': dx, dy must be 0 or 1" % text)
        return dx, dy
    try:
        rows = [[int(a) for a in r.split("-")] for r in text.split("/")]
        angles = [rows[0][0], rows[0][1], rows[1][0], rows[1][1]]
    except (ValueError, IndexError):
        raise RecordedDataError("phase '%s' is neither 'dx,dy' nor a cell such as 90-45/135-0" % text)
    for dy in (0, 1):
        for dx in (0, 1):
            if [SENSOR_CELL[((x + dx) & 1, (y + dy) & 1)] for x, y in ((0, 0), (1, 0), (0, 1), (1, 1))] == angles:
                return dx, dy
    raise RecordedDataError("phase '%s' is not an IMX250MZR cell" % text)


def _checked_imread(path, what, max_pixels):
    """cv2.imread of a file whose header declares at most max_pixels (image_header.py)."""
    try:
        check_image_file(path, max_pixels, what)
    except ImageHeaderError as e:
        raise RecordedDataError(str(e))
    return cv2.imread(str(path), cv2.IMREAD_UNCHANGED)


def read_mosaic(path, bits=0, max_pixels=DEFAULT_MAX_PIXELS):
    img = _checked_imread(path, "mosaic", max_pixels)
    if img is None or img.ndim != 2:
        raise RecordedDataError("%s is not a single-channel image" % path)
    if img.dtype == np.uint8:
        return img.astype(np.float32) / 255.0
    if img.dtype == np.uint16:
        full = float((1 << bits) - 1) if bits else 65535.0
        if img.max() > full:
            raise RecordedDataError("%s has values above its declared %d bits" % (path, bits))
        return img.astype(np.float32) / full
    if img.dtype == np.float32:
        return img
    raise RecordedDataError("%s has unsupported pixel type %s" % (path, img.dtype))


def _read_float(path, max_pixels=DEFAULT_MAX_PIXELS):
    img = _checked_imread(path, "truth plane", max_pixels)
    if img is None or img.dtype != np.float32 or img.ndim != 2:
        raise RecordedDataError("%s is missing or not a 32-bit float single-channel TIFF" % path)
    return img


def _read_meta(path):
    """meta.json: a regular file of at most MAX_META_BYTES holding a JSON object."""
    try:
        if not path.is_file():
            raise RecordedDataError("%s is not a regular file" % path)
        if path.stat().st_size > MAX_META_BYTES:
            raise RecordedDataError("%s is %d bytes, more than the limit of %d" % (path, path.stat().st_size, MAX_META_BYTES))
        meta = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise RecordedDataError("%s: %s" % (path, e))
    if not isinstance(meta, dict):
        raise RecordedDataError("%s is not a JSON object" % path)
    return meta


def read_mask(path, shape, max_pixels=DEFAULT_MAX_PIXELS):
    """mask.png -> bool [h, w] (True = ground truth): 8-bit grey of exactly 0 and 255, the mosaic's size."""
    img = _checked_imread(path, "mask", max_pixels)
    if img is None or img.ndim != 2 or img.dtype != np.uint8:
        raise RecordedDataError("%s is not an 8-bit single-channel image (%s); accepted: 8-bit grey PNG, "
                                "255 = ground truth, 0 = none" % (path, "unreadable" if img is None else
                                                                  "%s, %s" % (img.dtype, img.shape)))
    return _mask_from(img, 255, path, shape, "255 = ground truth, 0 = none")


def _mask_from(values, valid, where, shape, accepted):
    if values.shape != tuple(shape):
        raise RecordedDataError("%s is %dx%d, the mosaic is %dx%d" % (where, values.shape[1], values.shape[0],
                                                                     shape[1], shape[0]))
    bad = (values != 0) & (values != valid)
    if bad.any():
        y, x = (int(v[0]) for v in np.nonzero(bad))
        raise RecordedDataError("%s has the value %s at pixel (x %d, y %d) (%d such pixels); accepted: %s"
                                % (where, values[y, x], x, y, int(bad.sum()), accepted))
    return values == valid


class RecordedFrame:
    def __init__(self, directory):
        self.dir = Path(directory)
        self.name = self.dir.name
        meta = _read_meta(self.dir / "meta.json") if (self.dir / "meta.json").exists() else {}
        bits = meta.get("bits", 0)
        if not isinstance(bits, int) or isinstance(bits, bool) or not 0 <= bits <= 16:
            raise RecordedDataError("%s: \"bits\" is %r; accepted: an integer 1..16 (or absent: full 16-bit scale)"
                                    % (self.dir / "meta.json", bits))
        self.bits = bits
        self.phase = parse_phase(meta.get("phase", "0,0"))
        for candidate in ("mosaic.png", "mosaic.tiff", "mosaic.tif"):
            if (self.dir / candidate).is_file():
                self.mosaic_path = self.dir / candidate
                break
        else:
            raise RecordedDataError("%s has no mosaic.png or mosaic.tiff" % self.dir)

    def load(self):
        """(mosaic, truth S0, truth AoLP, truth DoLP), float32 [h, w]; DoLP 1 where absent."""
        return self.load_with_mask()[0]

    def load_with_mask(self):
        """(load()'s planes, mask): the mask bool [h, w] from mask.png, or None without one."""
        m = read_mosaic(self.mosaic_path, self.bits)
        s0 = _read_float(self.dir / "truth_s0.tiff")
        aolp = _read_float(self.dir / "truth_aolp.tiff")
        dolp = _read_float(self.dir / "truth_dolp.tiff") if (self.dir / "truth_dolp.tiff").is_file() else None
        for name, plane in (("truth_s0", s0), ("truth_aolp", aolp), ("truth_dolp", dolp)):
            if plane is not None and plane.shape != m.shape:
                raise RecordedDataError("%s: %s is %s, the mosaic is %s" % (self.dir, name, plane.shape, m.shape))
        if dolp is None:
            dolp = np.ones_like(s0)
        mask = read_mask(self.dir / MASK_FILE, m.shape) if (self.dir / MASK_FILE).exists() else None
        return (m, s0, aolp, dolp), mask


def _recording_module():
    """polard.recording: the installed package, else the one of this checkout (client/python)."""
    try:
        from polard import recording
    except ImportError:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "client" / "python"))
        from polard import recording
    return recording


def is_recording(path):
    return Path(path).suffix.lower() in RECORDING_SUFFIXES and Path(path).is_file()


class RecordingFrame:
    """Frame `index` of a polard recording, with its ground truth from the truth_* planes."""

    def __init__(self, path, index, bits, phase):
        self.dir = Path(path)  # what error messages name, as for a frame directory
        self.index = index
        self.name = "%s#%06d" % (self.dir.stem, index)
        self.bits = bits
        self.phase = phase
        self.mosaic_path = self.dir

    def load(self):
        return self.load_with_mask()[0]

    def load_with_mask(self):
        """(load()'s planes, mask): the mask bool [h, w] from the truth_mask plane, or None without one."""
        recording = _recording_module()
        try:
            with recording.Recording(self.dir) as rec:
                m = rec.mosaic(self.index)
                s0, aolp = (rec.plane(self.index, k) for k in TRUTH_PLANES)
                dolp = rec.plane(self.index, "truth_dolp") if "truth_dolp" in rec.planes else np.ones_like(s0)
                mask = rec.plane(self.index, MASK_PLANE) if MASK_PLANE in rec.planes else None
        except (recording.RecordingError, KeyError, IndexError) as e:
            raise RecordedDataError("%s frame %d: %s" % (self.dir, self.index, e))
        if mask is not None:
            mask = _mask_from(mask, 1.0, "%s frame %d plane %s" % (self.dir, self.index, MASK_PLANE), m.shape,
                              "1 = ground truth, 0 = none")
        return (m, s0, aolp, dolp), mask


def recording_frames(path):
    """RecordingFrame for every complete frame of the recording at `path` (which must carry the truth)."""
    recording = _recording_module()
    try:
        with recording.Recording(path) as rec:
            missing = [k for k in TRUTH_PLANES if k not in rec.planes]
            if missing:
                raise RecordedDataError(
                    "%s has no %s plane (its planes: %s): fine-tuning needs the ground truth as /planes/truth_s0 "
                    "and /planes/truth_aolp (float32 [frames, height, width], optional truth_dolp) listed in the "
                    "root attribute planes (docs/training.md)" % (path, " or ".join(missing),
                                                                  ", ".join(rec.planes) or "none"))
            frames = [RecordingFrame(path, i, rec.bits, rec.metadata(i)["phase"]) for i in range(len(rec))]
    except recording.RecordingError as e:
        raise RecordedDataError(str(e))
    if not frames:
        raise RecordedDataError("%s holds no complete frames" % path)
    return frames


def _is_validation(name, fraction):
    return int(hashlib.sha1(name.encode()).hexdigest()[:8], 16) % 1000 < fraction * 1000


# Loaded frames kept in memory (planes, mask, crop origins) when cache_frames is None: as many as
# fit in this many bytes, at least 4. A full 2448x2048 frame with its mask and tile-128 origins
# is about 110 MB; reloading one took 0.5 s here, more than a training step at batch 16.
CACHE_BYTES = 2 << 30


class RecordedDataset:
    def __init__(self, root, split="train", val_fraction=0.25, cache_frames=None):
        root = Path(root)
        if is_recording(root):
            frames = recording_frames(root)
        elif not root.is_dir():
            raise RecordedDataError("recorded data %s is neither a directory of frames nor a recording (%s)"
                                    % (root, ", ".join(RECORDING_SUFFIXES)))
        else:
            frames = [RecordedFrame(d) for d in sorted(root.iterdir()) if (d / "truth_s0.tiff").is_file()]
        if not frames:
            raise RecordedDataError("%s holds no frame directories with truth_s0.tiff" % root)
        val = [f for f in frames if _is_validation(f.name, val_fraction)]
        train = [f for f in frames if not _is_validation(f.name, val_fraction)]
        if len(frames) >= 2 and not val:
            val, train = train[-1:], train[:-1]
        if len(frames) >= 2 and not train:
            train, val = val[:1], val[1:]
        self.frames = {"train": train, "val": val, "all": frames}[split] or frames
        self.root = root
        self._cache = OrderedDict()
        self._cache_size = cache_frames  # None: set from the first frame's size (CACHE_BYTES)

    def __len__(self):
        return len(self.frames)

    def _entry(self, i):
        f = self.frames[i]
        if f.name not in self._cache:
            planes, mask = f.load_with_mask()
            self._cache[f.name] = {"planes": planes, "mask": mask, "origins": {}}
            if self._cache_size is None:
                # planes + mask + (for masked frames) about one int64 pair of crop origins per 4 pixels
                per_frame = sum(p.nbytes for p in planes) + (5 * mask.size if mask is not None else 0)
                self._cache_size = max(4, int(CACHE_BYTES // max(per_frame, 1)))
            if len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        self._cache.move_to_end(f.name)
        return f, self._cache[f.name]

    def frame(self, i):
        """(frame, (mosaic, s0, aolp, dolp))."""
        f, e = self._entry(i)
        return f, e["planes"]

    def mask(self, i):
        """Frame i's mask (bool [h, w], True = ground truth), or None when it has none."""
        return self._entry(i)[1]["mask"]

    def _masked_origins(self, f, entry, tile, px, py):
        """Crop origins (y0, x0) of parity (py, px) to draw from in a masked frame: those whose
        tile x tile crop has at least CROP_MIN_VALID valid pixels, or, where none has, at least
        half the valid pixels of the frame's best crop. Never a crop without a valid pixel."""
        key = (tile, px, py)
        if key not in entry["origins"]:
            mask = entry["mask"]
            h, w = mask.shape
            ii = np.zeros((h + 1, w + 1), np.int64)
            ii[1:, 1:] = np.cumsum(np.cumsum(mask, axis=0, dtype=np.int64), axis=1)
            ys = np.arange(py, h - tile + 1, 2)
            xs = np.arange(px, w - tile + 1, 2)
            counts = (ii[np.ix_(ys + tile, xs + tile)] - ii[np.ix_(ys, xs + tile)] - ii[np.ix_(ys + tile, xs)]
                      + ii[np.ix_(ys, xs)])
            best = int(counts.max())
            if best == 0:
                raise RecordedDataError("%s: its mask has no valid pixel in any %dx%d crop in the model's phase "
                                        "(%d valid pixels in all)" % (f.dir, tile, tile, int(mask.sum())))
            need = int(math.ceil(CROP_MIN_VALID * tile * tile))
            if best < need:
                need = max(1, (best + 1) // 2)
            iy, ix = np.nonzero(counts >= need)
            entry["origins"][key] = np.stack((ys[iy], xs[ix]), axis=1)
        return entry["origins"][key]

    def batch(self, rng, count, tile, model_phase):
        """`count` random tile x tile crops in the model's phase: dict of (count, 1, tile, tile)
        arrays "mosaic", "s0", "aolp", "dolp", and "mask" (1 = ground truth, 0 = none) when the
        frame has a mask. The crops of a masked frame are drawn among those with valid pixels
        (_masked_origins); a frame without a mask is cropped uniformly, as before masks existed."""
        fi = int(rng.integers(len(self.frames)))
        f, entry = self._entry(fi)
        m, s0, aolp, dolp = entry["planes"]
        mask = entry["mask"]
        h, w = m.shape
        if h < tile + 2 or w < tile + 2:
            raise RecordedDataError("%s is %dx%d, smaller than a %d tile (+2)" % (f.dir, w, h, tile))
        names = ("mosaic", "s0", "aolp", "dolp") + (("mask",) if mask is not None else ())
        planes = (m, s0, aolp, dolp) + ((mask,) if mask is not None else ())
        out = {k: [] for k in names}
        # crop origin parity that puts the frame into the model's phase
        px = (f.phase[0] ^ model_phase[0]) & 1
        py = (f.phase[1] ^ model_phase[1]) & 1
        origins = self._masked_origins(f, entry, tile, px, py) if mask is not None else None
        for _ in range(count):
            if origins is None:
                x0 = 2 * int(rng.integers(0, (w - tile - px) // 2 + 1)) + px
                y0 = 2 * int(rng.integers(0, (h - tile - py) // 2 + 1)) + py
            else:
                y0, x0 = (int(v) for v in origins[int(rng.integers(len(origins)))])
            for k, plane in zip(names, planes):
                out[k].append(plane[y0:y0 + tile, x0:x0 + tile])
        return {k: np.stack(v)[:, None].astype(np.float32) for k, v in out.items()}

    def whole_frames(self, model_phase, with_mask=False):
        """Every frame cropped to the model's phase and even size: [(name, m, s0, aolp, dolp)],
        with with_mask [(name, m, s0, aolp, dolp, mask or None)]."""
        out = []
        for i in range(len(self.frames)):
            f, entry = self._entry(i)
            m, s0, aolp, dolp = entry["planes"]
            mask = entry["mask"]
            px = (f.phase[0] ^ model_phase[0]) & 1
            py = (f.phase[1] ^ model_phase[1]) & 1
            h = (m.shape[0] - py) // 2 * 2
            w = (m.shape[1] - px) // 2 * 2
            sl = (slice(py, py + h), slice(px, px + w))
            row = (f.name, m[sl], s0[sl], aolp[sl], dolp[sl])
            out.append(row + ((None if mask is None else mask[sl]),) if with_mask else row)
        return out


def describe(root):
    if is_recording(root):
        return "recorded frames from the recording %s (%d frames)" % (os.path.abspath(root), len(recording_frames(root)))
    frames = [d for d in sorted(Path(root).iterdir()) if (d / "truth_s0.tiff").is_file()]
    masked = sum(1 for d in frames if (d / MASK_FILE).exists())
    return "recorded frames from %s (%d frames)%s" % (os.path.abspath(root), len(frames),
                                                     ", %d of them with a mask" % masked if masked else "")
