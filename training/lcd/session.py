"""The layout of an LCD session directory: what `lcd-acquire` writes and `lcd-truth` reads.

    SESSION/session.json            this module's Session, as JSON (format "polard-lcd-session")
    SESSION/shown/board.png         the ChArUco board as shown, 8-bit grey, screen size
    SESSION/shown/black.png         the black image as shown
    SESSION/shown/image-NNN.png     the natural image shown at pose NNN
    SESSION/pose-NNN/board/KK/      `polarctl snapshot` directories (raw.png: 16-bit sensor
    SESSION/pose-NNN/image/KK/      codes, metadata.json: the frame's header), KK = 00 ..
    SESSION/pose-NNN/black/KK/      frames_per_image - 1 (averaged by the ground truth)

Screen coordinates: pixel (i, j) of a shown image covers [i, i+1) x [j, j+1), its centre at
(i + 0.5, j + 0.5); sensor coordinates likewise, in full-sensor pixels. A pose's homography
maps screen coordinates to sensor coordinates in these conventions (OpenCV's integer-centred
corner positions get 0.5 added on both sides).

Everything read here is outside input: every field is checked, and an error names the file, the
field and what is accepted.
"""
import json
import os
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

FORMAT = "polard-lcd-session"
VERSION = 1
KINDS = ("board", "image", "black")
MAX_POSES = 1000
MAX_FRAMES_PER_IMAGE = 64
MAX_SCREEN_SIDE = 16384


class SessionError(ValueError):
    """A session directory or file that is not what this module writes."""


@dataclass
class Pose:
    index: int
    image: str                     # shown/image-NNN.png
    board_detected: bool = False
    board_corners: int = 0
    saturated_fraction: float = 0.0
    dark_fraction: float = 0.0
    problems: list = field(default_factory=list)   # human-readable reasons a pose is not usable
    simulated_homography: list = None               # 9 floats, row-major; simulations only

    @property
    def dir_name(self):
        return "pose-%03d" % self.index

    @property
    def accepted(self):
        return self.board_detected and not self.problems


@dataclass
class Session:
    screen_width: int
    screen_height: int
    display: str                   # "window:<monitor>" or "fake-camera:<screen dir>"
    board: dict                    # training.lcd.board.BoardSpec as a dict
    camera: dict                   # serial, width, height, pixel_bits, exposure_us, gain_db, phase
    frames_per_image: int = 1
    settle_seconds: float = 0.0
    poses: list = field(default_factory=list)      # [Pose]
    simulation: dict = None        # the fake camera's LCD settings, for simulated sessions
    created: str = ""

    def to_json(self):
        d = asdict(self)
        d = {"format": FORMAT, "version": VERSION, **d}
        return json.dumps(d, indent=1, sort_keys=False)


def session_path(directory):
    return Path(directory) / "session.json"


def save(directory, session):
    """Writes session.json atomically (a reader never sees half a file)."""
    path = session_path(directory)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(session.to_json() + "\n")
    os.replace(tmp, path)


def capture_dir(directory, pose_index, kind, frame):
    if kind not in KINDS:
        raise ValueError("capture kind %r is not one of %s" % (kind, ", ".join(KINDS)))
    return Path(directory) / ("pose-%03d" % pose_index) / kind / ("%02d" % frame)


def _need(d, key, kind, where, check=None, accepted=""):
    if key not in d:
        raise SessionError("%s: field %r is missing" % (where, key))
    v = d[key]
    ok = isinstance(v, kind) and not (kind is int and isinstance(v, bool))
    if ok and check is not None:
        ok = check(v)
    if not ok:
        raise SessionError("%s: field %r is %r; accepted: %s" % (where, key, v, accepted or kind.__name__))
    return v


def load(directory):
    """The Session in `directory`, every field checked (SessionError names the bad one)."""
    path = session_path(directory)
    try:
        if path.stat().st_size > 16 << 20:
            raise SessionError("%s: larger than 16 MiB" % path)
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise SessionError("%s: no session.json (is this an lcd-acquire session directory?)" % path) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SessionError("%s: not JSON: %s" % (path, e)) from None
    where = str(path)
    if not isinstance(d, dict):
        raise SessionError("%s: not a JSON object" % where)
    _need(d, "format", str, where, lambda v: v == FORMAT, repr(FORMAT))
    _need(d, "version", int, where, lambda v: v == VERSION, str(VERSION))
    side = lambda v: 1 <= v <= MAX_SCREEN_SIDE
    s = Session(
        screen_width=_need(d, "screen_width", int, where, side, "1..%d" % MAX_SCREEN_SIDE),
        screen_height=_need(d, "screen_height", int, where, side, "1..%d" % MAX_SCREEN_SIDE),
        display=_need(d, "display", str, where),
        board=_need(d, "board", dict, where),
        camera=_need(d, "camera", dict, where),
        frames_per_image=_need(d, "frames_per_image", int, where, lambda v: 1 <= v <= MAX_FRAMES_PER_IMAGE,
                               "1..%d" % MAX_FRAMES_PER_IMAGE),
        settle_seconds=float(_need(d, "settle_seconds", (int, float), where, lambda v: 0 <= v <= 60, "0..60")),
        simulation=d.get("simulation"),
        created=d.get("created", ""),
    )
    if s.simulation is not None and not isinstance(s.simulation, dict):
        raise SessionError("%s: field 'simulation' is %r; accepted: an object or null" % (where, s.simulation))
    poses = _need(d, "poses", list, where, lambda v: len(v) <= MAX_POSES, "a list of at most %d poses" % MAX_POSES)
    for k, p in enumerate(poses):
        pw = "%s: poses[%d]" % (where, k)
        if not isinstance(p, dict):
            raise SessionError("%s: not an object" % pw)
        index = _need(p, "index", int, pw, lambda v: 0 <= v < MAX_POSES, "0..%d" % (MAX_POSES - 1))
        image = _need(p, "image", str, pw, lambda v: re.fullmatch(r"shown/image-\d{3}\.png", v) is not None,
                      "shown/image-NNN.png")
        h = p.get("simulated_homography")
        if h is not None and not (isinstance(h, list) and len(h) == 9
                                  and all(isinstance(x, (int, float)) and np.isfinite(x) for x in h)):
            raise SessionError("%s: field 'simulated_homography' is %r; accepted: 9 finite numbers or null" % (pw, h))
        s.poses.append(Pose(
            index=index, image=image,
            board_detected=_need(p, "board_detected", bool, pw),
            board_corners=_need(p, "board_corners", int, pw, lambda v: v >= 0, ">= 0"),
            saturated_fraction=float(_need(p, "saturated_fraction", (int, float), pw, lambda v: 0 <= v <= 1, "0..1")),
            dark_fraction=float(_need(p, "dark_fraction", (int, float), pw, lambda v: 0 <= v <= 1, "0..1")),
            problems=[str(x) for x in _need(p, "problems", list, pw)],
            simulated_homography=h))
    if len({p.index for p in s.poses}) != len(s.poses):
        raise SessionError("%s: two poses have the same index" % where)
    return s


def read_image(path, max_side=MAX_SCREEN_SIDE):
    """A grey 8- or 16-bit PNG as float32 in [0, 1] (a shown image)."""
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED | cv2.IMREAD_ANYDEPTH)
    if img is None:
        raise SessionError("%s: missing or not a readable image" % path)
    if img.ndim != 2:
        raise SessionError("%s: %d channels; accepted: one (grey)" % (path, img.shape[2]))
    if max(img.shape) > max_side:
        raise SessionError("%s: %dx%d is larger than %d on a side" % (path, img.shape[1], img.shape[0], max_side))
    if img.dtype == np.uint8:
        return img.astype(np.float32) / 255.0
    if img.dtype == np.uint16:
        return img.astype(np.float32) / 65535.0
    raise SessionError("%s: pixel type %s; accepted: 8- or 16-bit" % (path, img.dtype))


def read_capture(directory):
    """(codes uint16 [h, w], metadata dict) of one `polarctl snapshot` directory."""
    directory = Path(directory)
    raw = cv2.imread(str(directory / "raw.png"), cv2.IMREAD_UNCHANGED | cv2.IMREAD_ANYDEPTH)
    if raw is None:
        raise SessionError("%s: no readable raw.png" % directory)
    if raw.ndim != 2 or raw.dtype != np.uint16:
        raise SessionError("%s/raw.png: not 16-bit grey sensor codes" % directory)
    try:
        meta = json.loads((directory / "metadata.json").read_text())
    except FileNotFoundError:
        raise SessionError("%s: no metadata.json" % directory) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SessionError("%s/metadata.json: not JSON: %s" % (directory, e)) from None
    if not isinstance(meta, dict):
        raise SessionError("%s/metadata.json: not a JSON object" % directory)
    return raw, meta
