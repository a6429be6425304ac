"""polard recordings (REC.h5: docs/recording.md, layout version 1) as numpy arrays with metadata.

    from polard.recording import Recording

    with Recording("REC.h5") as rec:
        print(rec.info["camera_serial"], rec.info["pixel_format"], len(rec), "frames")
        codes, meta = rec.frame(0)       # uint16 (height, width) sensor codes, the /frames row
        for codes, meta in rec:          # every complete frame, in order
            print(meta["sequence"], meta["timestamp_ns"], meta["phase"])
        rec.plane(0, "aolp")             # float32 (height, width), for a file with /planes/aolp
        rec.plane(0, "validity")         # uint8 bits (docs/confidence.md), for a file with /planes/validity
        rec.losses                       # [{"after_sequence", "count", "cause"}]: frames not in the file

`len(rec)` counts the complete frames: the smallest extent of /mosaic, /frames and every
/planes/<name>, so a file whose writer was killed (SIGKILL, power loss) reads up to the last
frame it completed. Every attribute and dataset is checked against the layout before it is
read (a file that is not a polard recording, or a hostile one, gets a RecordingError naming
the attribute or dataset and what is accepted), so no read allocates more than one frame.

`python3 -m polard.recording REC.h5` (installed: `polar-recording REC.h5`) prints a summary.
Needs Debian's python3-h5py and python3-numpy.
"""
import sys

import numpy as np

FORMAT_NAME = "polard-recording"
FORMAT_VERSION = 1
PIXEL_BITS = (8, 10, 12, 16)
MAX_SIDE = 65536  # the writer's limit on width and height (recording_file.h)
MAX_PIXELS = 1 << 28  # the C++ reader's limit on one frame (recording_layout.h kMaxPixels)
MAX_ATTRIBUTE_VALUES = 1 << 15  # root attributes are scalars; a hostile array is not read

# /frames and /losses rows (recording_file.h FrameRecord, LossRecord): field -> (kind, bytes).
FRAME_FIELDS = {
    "frame_id": ("u", 8), "sequence": ("u", 8), "session": ("u", 8), "timestamp_ns": ("u", 8),
    "host_timestamp_ns": ("u", 8), "exposure_us": ("f", 8), "gain_db": ("f", 8),
    "phase_dx": ("u", 1), "phase_dy": ("u", 1), "lost_before": ("u", 8),
}
LOSS_FIELDS = {"after_sequence": ("u", 8), "count": ("u", 8), "cause": ("u", 1)}
LOSS_CAUSES = {1: "writer_queue_full", 2: "sequence_gap", 3: "source_restarted"}
# Planes stored as uint8 (the confidence bits of docs/confidence.md); every other one is float32.
U8_PLANES = ("validity",)
# Root attributes every recording has, with their Python type once read.
REQUIRED_ATTRIBUTES = {"polard_format": str, "polard_format_version": int, "pixel_bits": int,
                       "width": int, "height": int, "pixel_format": str, "camera_serial": str}


class RecordingError(Exception):
    """A file that is not a readable polard recording, with the attribute or dataset that says so."""


def _h5py():
    try:
        import h5py
    except ImportError:
        raise RecordingError("reading recordings needs h5py: on Debian `apt install python3-h5py`, "
                             "and a virtual environment made with --system-site-packages")
    return h5py


def _plain(value):
    """An HDF5 attribute value as Python: str for strings (variable or fixed length), int/float, lists."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()] if value.ndim else _plain(value[()])
    if isinstance(value, np.generic):
        return value.item()
    return value


def _field_type(dtype, name):
    return dtype.fields[name][0]


class Recording:
    """One recording, opened read-only. Use as a context manager, or close()."""

    def __init__(self, path, locking=None):
        """path: the .h5 file. locking: passed to h5py.File (False reads a file another process still
        holds open for writing; HDF5 refuses that by default)."""
        h5py = _h5py()
        self.path = str(path)
        options = {} if locking is None else {"locking": locking}
        try:
            self._file = h5py.File(self.path, "r", **options)
        except (OSError, ValueError) as e:
            if "unable to lock file" in str(e):
                raise RecordingError("%s: another process holds it open for writing (a recording in progress?): "
                                     "Recording(path, locking=False) reads its complete frames (%s)" % (self.path, e))
            raise RecordingError("%s: cannot open as HDF5 (%s); is it a polard recording (docs/recording.md)?"
                                 % (self.path, e))
        try:
            self._check()
        except Exception:
            self._file.close()
            raise

    # -- checks against the layout -------------------------------------------------------------
    def _error(self, what):
        return RecordingError("%s: %s (layout: docs/recording.md, version %d)" % (self.path, what, FORMAT_VERSION))

    def _check(self):
        h5py = _h5py()
        f = self._file
        self.info = {}
        for name in f.attrs:
            try:
                space = f.attrs.get_id(name).shape
                if int(np.prod(space, dtype=np.int64)) > MAX_ATTRIBUTE_VALUES:
                    raise self._error("root attribute %s holds %s values; accepted: at most %d"
                                      % (name, "x".join(map(str, space)), MAX_ATTRIBUTE_VALUES))
                self.info[name] = _plain(f.attrs[name])
            except (OSError, TypeError, ValueError) as e:  # a type h5py cannot read, a damaged heap
                raise self._error("root attribute %s cannot be read: %s" % (name, e))
        fmt = self.info.get("polard_format")
        if fmt != FORMAT_NAME:
            raise self._error("root attribute polard_format is %r, not %r: not a polard recording"
                              % (fmt, FORMAT_NAME))
        for name, kind in REQUIRED_ATTRIBUTES.items():
            value = self.info.get(name)
            if value is None:
                raise self._error("root attribute %s is missing" % name)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise self._error("root attribute %s is %r; accepted: %s" % (name, value, kind.__name__))
        if self.info["polard_format_version"] != FORMAT_VERSION:
            raise self._error("polard_format_version is %d; this reader reads version %d (a newer polard "
                              "wrote it: update client/python)" % (self.info["polard_format_version"], FORMAT_VERSION))
        for name in ("complete", "frames_lost"):
            value = self.info.get(name, 0)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0 or (name == "complete" and value > 1):
                raise self._error("root attribute %s is %r; accepted: %s"
                                  % (name, value, "0 or 1" if name == "complete" else "an integer >= 0"))
        self.bits = self.info["pixel_bits"]
        if self.bits not in PIXEL_BITS:
            raise self._error("pixel_bits is %d; accepted: %s" % (self.bits, ", ".join(map(str, PIXEL_BITS))))
        self.width, self.height = self.info["width"], self.info["height"]
        for name, side in (("width", self.width), ("height", self.height)):
            if not 1 <= side <= MAX_SIDE:
                raise self._error("%s is %d; accepted: 1..%d" % (name, side, MAX_SIDE))
        if self.width * self.height > MAX_PIXELS:
            raise self._error("size %dx%d is more than %d pixels a frame" % (self.width, self.height, MAX_PIXELS))

        self._mosaic = self._dataset("mosaic", h5py)
        if self._mosaic.dtype != np.dtype("uint16") and not (self._mosaic.dtype.kind == "u"
                                                             and self._mosaic.dtype.itemsize == 2):
            raise self._error("/mosaic holds %s; accepted: uint16 sensor codes" % self._mosaic.dtype)
        self._check_frames_shape("/mosaic", self._mosaic)

        self._frames = self._dataset("frames", h5py)
        self._check_compound("/frames", self._frames, FRAME_FIELDS)

        self._losses = f.get("losses")
        if self._losses is not None:
            if not isinstance(self._losses, h5py.Dataset):
                raise self._error("/losses is not a dataset")
            self._check_compound("/losses", self._losses, LOSS_FIELDS)

        # The planes: those the root attribute "planes" lists ("s0,aolp,dolp"), in its order, as
        # the C++ reader takes them; a file without the attribute (written with h5py, say): every
        # dataset of /planes, by name.
        self._planes = {}
        group = f.get("planes")
        if group is not None and not isinstance(group, h5py.Group):
            raise self._error("/planes is not a group")
        listed = self.info.get("planes")
        if listed is not None and not isinstance(listed, str):
            raise self._error("root attribute planes is %r; accepted: names separated by commas" % (listed,))
        names = [n for n in listed.split(",") if n] if listed is not None else sorted(group or [])
        for name in names:
            d = group.get(name) if group is not None else None
            if d is None:
                raise self._error("the attribute planes names %s but /planes/%s is missing" % (name, name))
            if not isinstance(d, h5py.Dataset):
                raise self._error("/planes/%s is not a dataset" % name)
            if name in U8_PLANES:
                if d.dtype != np.dtype("uint8"):
                    raise self._error("/planes/%s holds %s; accepted: uint8" % (name, d.dtype))
            elif d.dtype != np.dtype("float32") and not (d.dtype.kind == "f" and d.dtype.itemsize == 4):
                raise self._error("/planes/%s holds %s; accepted: float32" % (name, d.dtype))
            self._check_frames_shape("/planes/" + name, d)
            self._planes[name] = d
        self.planes = names

        # Complete frames: a frame's row is written after its mosaic and planes, so a killed
        # writer may leave one more mosaic (or plane) than rows, never a row without its data.
        extents = [self._mosaic.shape[0], self._frames.shape[0]] + [d.shape[0] for d in self._planes.values()]
        self._count = int(min(extents))

    def _dataset(self, name, h5py):
        d = self._file.get(name)
        if d is None:
            raise self._error("/%s is missing" % name)
        if not isinstance(d, h5py.Dataset):
            raise self._error("/%s is not a dataset" % name)
        return d

    def _check_frames_shape(self, name, d):
        if d.ndim != 3 or tuple(d.shape[1:]) != (self.height, self.width):
            raise self._error("%s has shape %s; accepted: (frames, %d, %d) from the height and width attributes"
                              % (name, tuple(d.shape), self.height, self.width))

    def _check_compound(self, name, d, fields):
        if d.ndim != 1 or d.dtype.fields is None:
            raise self._error("%s is %s of shape %s; accepted: a one-dimensional compound dataset with fields %s"
                              % (name, d.dtype, tuple(d.shape), ", ".join(fields)))
        for field, (kind, size) in fields.items():
            if field not in d.dtype.fields:
                raise self._error("%s has no field %s (it has %s)" % (name, field, ", ".join(d.dtype.names)))
            t = _field_type(d.dtype, field)
            if t.kind != kind or t.itemsize != size or t.shape:
                raise self._error("%s field %s is %s; accepted: %s%d" % (name, field, t, kind, size))

    # -- reading ---------------------------------------------------------------------------------
    def __len__(self):
        return self._count

    @property
    def frames(self):
        """Complete frames (the same as len())."""
        return self._count

    @property
    def complete(self):
        """True when the writer closed the file as complete (False: stopped, killed, or still writing)."""
        return bool(self.info.get("complete", 0))

    @property
    def frames_lost(self):
        return int(self.info.get("frames_lost", 0))

    @property
    def losses(self):
        """Rows of /losses: frames that never reached the file, with the cause's name."""
        if self._losses is None or self._losses.shape[0] == 0:
            return []
        rows = self._losses[:]
        return [{"after_sequence": int(r["after_sequence"]), "count": int(r["count"]),
                 "cause": LOSS_CAUSES.get(int(r["cause"]), "unknown (%d)" % int(r["cause"]))} for r in rows]

    def _index(self, i):
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
            raise TypeError("frame index %r: an integer" % (i,))
        n = self._count
        j = int(i) + n if i < 0 else int(i)
        if not 0 <= j < n:
            raise IndexError("frame %d: %s has %d complete frame(s)" % (i, self.path, n))
        return j

    def _read(self, name, d, j):
        try:
            return d[j]
        except (OSError, ValueError) as e:  # a damaged chunk, a filter HDF5 lacks
            raise self._error("%s frame %d cannot be read: %s" % (name, j, e))

    def metadata(self, i):
        """The /frames row of frame i as a dict (ints and floats; "phase" = (phase_dx, phase_dy))."""
        j = self._index(i)
        row = self._read("/frames", self._frames, j)
        meta = {"index": j}
        for field in row.dtype.names:
            meta[field] = row[field].item()
        meta["phase"] = (meta["phase_dx"], meta["phase_dy"])
        return meta

    def codes(self, i, check=True):
        """Sensor codes of frame i: uint16 (height, width). check: refuse codes above 2^pixel_bits - 1."""
        j = self._index(i)
        codes = np.asarray(self._read("/mosaic", self._mosaic, j), dtype=np.uint16)
        if check and self.bits < 16:
            top = int(codes.max()) if codes.size else 0
            if top > (1 << self.bits) - 1:
                raise self._error("/mosaic frame %d holds code %d, above the %d-bit maximum %d"
                                  % (j, top, self.bits, (1 << self.bits) - 1))
        return codes

    def frame(self, i):
        """(codes uint16 (height, width), metadata dict) of frame i; negative i counts from the end."""
        return self.codes(i), self.metadata(i)

    def mosaic(self, i):
        """Frame i normalised to [0, 1] as float32 (codes / (2^pixel_bits - 1)), as polard demosaics it."""
        return self.codes(i).astype(np.float32) / float((1 << self.bits) - 1)

    def plane(self, i, name):
        """Plane `name` (/planes/<name>) of frame i: float32 (height, width); validity uint8."""
        d = self._planes.get(name)
        if d is None:
            raise KeyError("%s has no plane %r (it has: %s)" % (self.path, name, ", ".join(self.planes) or "none"))
        j = self._index(i)
        return np.asarray(self._read("/planes/" + name, d, j), dtype=np.uint8 if name in U8_PLANES else np.float32)

    def table(self):
        """Every complete frame's /frames row as one numpy structured array (for analysis)."""
        return self._frames[:self._count]

    def __getitem__(self, i):
        """rec[i] is rec.frame(i)."""
        return self.frame(i)

    def __iter__(self):
        for i in range(self._count):
            yield self.frame(i)

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def summary(self):
        """A few lines about the file: camera, format, frames, duration, losses, planes."""
        info = self.info
        lines = ["%s: %s %s %s, %s %dx%d (%d bit), %d frame(s)%s" % (
            self.path, info.get("camera_vendor", ""), info.get("camera_model", ""), info["camera_serial"],
            info["pixel_format"], self.width, self.height, self.bits, self._count,
            "" if self.complete else " (not complete: stopped early or still being written)")]
        if self._count >= 2:
            t = self._frames[:self._count]["host_timestamp_ns"]
            seconds = (int(t[-1]) - int(t[0])) / 1e9
            if seconds > 0:
                lines.append("duration %.3f s, %.2f fps" % (seconds, (self._count - 1) / seconds))
        losses = self.losses
        by_cause = {}
        for loss in losses:
            by_cause[loss["cause"]] = by_cause.get(loss["cause"], 0) + loss["count"]
        lines.append("frames lost %d%s" % (self.frames_lost, "".join(
            ", %s %d" % kv for kv in sorted(by_cause.items()))))
        lines.append("source %s, created %s, compression %s, planes %s" % (
            info.get("source", "?"), info.get("created_utc", "?"), info.get("compression", "?"),
            ", ".join(self.planes) or "none"))
        return "\n".join(lines)


def main(argv=None):
    import argparse
    p = argparse.ArgumentParser(prog="polar-recording", description="Summarise polard recordings (REC.h5).")
    p.add_argument("files", nargs="+", metavar="REC.h5")
    p.add_argument("--frames", action="store_true", help="also one line per frame (its /frames row)")
    a = p.parse_args(argv)
    status = 0
    for path in a.files:
        try:
            with Recording(path) as rec:
                print(rec.summary())
                if a.frames:
                    for i in range(len(rec)):
                        m = rec.metadata(i)
                        print("  %d seq %d frame_id %d t %d exposure %.1f us gain %.2f dB phase %d,%d lost_before %d"
                              % (i, m["sequence"], m["frame_id"], m["timestamp_ns"], m["exposure_us"], m["gain_db"],
                                 m["phase_dx"], m["phase_dy"], m["lost_before"]))
        except RecordingError as e:
            print("polar-recording: %s" % e, file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
