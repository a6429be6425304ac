"""Writes polard recordings with h5py in the exact layout of daemon/recording/recording_file.h
(docs/recording.md, version 1), for the reader's tests (and training's): root attributes with
the writer's types (strings variable-length UTF-8, ints int32, complete uint8, frames_lost
uint64), /mosaic uint16 [N, H, W] chunked one frame per chunk, /frames and /losses packed
compounds in the header's field order, optional /planes/<name> float32 [N, H, W] (validity uint8); per frame
the mosaic and planes first, then the /frames row, then a flush, as the C++ writer does."""
import h5py
import numpy as np

FRAME_DTYPE = np.dtype([("frame_id", "<u8"), ("sequence", "<u8"), ("session", "<u8"), ("timestamp_ns", "<u8"),
                        ("host_timestamp_ns", "<u8"), ("exposure_us", "<f8"), ("gain_db", "<f8"),
                        ("phase_dx", "u1"), ("phase_dy", "u1"), ("lost_before", "<u8")])
LOSS_DTYPE = np.dtype([("after_sequence", "<u8"), ("count", "<u8"), ("cause", "u1")])


def frame_row(i, phase=(0, 0), lost_before=0):
    """The /frames row the tests give frame i (sequence i + 1, 40 ms apart)."""
    return (1000 + i, i + 1, 7, 5_000_000 + 40_000_000 * i, 1_700_000_000_000_000_000 + 40_000_000 * i,
            1000.0 + i, 0.5 * i, phase[0], phase[1], lost_before)


def frame_codes(i, height, width, bits, seed=19):
    """Reproducible sensor codes of frame i: 0 .. 2^bits - 1."""
    return np.random.default_rng(seed * 1000 + i).integers(0, 1 << bits, size=(height, width), dtype=np.uint16)


class LayoutWriter:
    """A recording being written frame by frame; the attributes are the writer's (recording_file.h)."""

    def __init__(self, path, width=8, height=6, bits=12, pixel_format="Mono12p", serial="PY19", planes=(),
                 compression="none", config="[camera]\nserial = PY19\n"):
        self.f = h5py.File(path, "w", libver="earliest")  # the C++ writer's default libver: not SWMR
        self.width, self.height, self.bits = width, height, bits
        a = self.f.attrs
        for name, value in (("polard_format", "polard-recording"), ("source", "recording_layout.py"),
                            ("created_utc", "2026-12-18T01:02:03Z"), ("camera_serial", serial),
                            ("camera_vendor", "polard"), ("camera_model", "fake"), ("pixel_format", pixel_format),
                            ("config", config), ("compression", compression), ("planes", ",".join(planes))):
            a.create(name, value, dtype=h5py.string_dtype("utf-8"))
        for name, value in (("polard_format_version", 1), ("pixel_bits", bits), ("width", width), ("height", height)):
            a.create(name, np.int32(value), dtype=np.int32)
        a.create("complete", np.uint8(0), dtype=np.uint8)
        a.create("frames_lost", np.uint64(0), dtype=np.uint64)
        self.mosaic = self.f.create_dataset("mosaic", (0, height, width), np.uint16, maxshape=(None, height, width),
                                            chunks=(1, height, width))
        self.frames = self.f.create_dataset("frames", (0,), FRAME_DTYPE, maxshape=(None,), chunks=(64,))
        self.losses = self.f.create_dataset("losses", (0,), LOSS_DTYPE, maxshape=(None,), chunks=(64,))
        self.planes = {}
        if planes:
            g = self.f.create_group("planes")
            for name in planes:
                # validity is uint8, as the C++ writer stores it (recording_file.h, is_u8_plane).
                self.planes[name] = g.create_dataset(name, (0, height, width),
                                                     np.uint8 if name == "validity" else np.float32,
                                                     maxshape=(None, height, width), chunks=(1, height, width))
        self.lost = 0

    def append(self, codes, row, planes=None, row_too=True):
        """One frame: mosaic, planes, then (unless row_too is False: a writer killed in between) its row."""
        n = self.mosaic.shape[0]
        self.mosaic.resize(n + 1, axis=0)
        self.mosaic[n] = codes
        for name, d in self.planes.items():
            d.resize(n + 1, axis=0)
            d[n] = planes[name]
        if row_too:
            self.frames.resize(n + 1, axis=0)
            self.frames[n] = row
        self.f.flush()

    def add_loss(self, after_sequence, count, cause):
        n = self.losses.shape[0]
        self.losses.resize(n + 1, axis=0)
        self.losses[n] = (after_sequence, count, cause)
        self.lost += count
        self.f.attrs.create("frames_lost", np.uint64(self.lost), dtype=np.uint64)
        self.f.flush()

    def close(self, complete=True):
        self.f.attrs.create("complete", np.uint8(1 if complete else 0), dtype=np.uint8)
        self.f.attrs.create("frames_lost", np.uint64(self.lost), dtype=np.uint64)
        self.f.close()


def write_recording(path, frames=3, width=8, height=6, bits=12, planes=(), complete=True, phase=(0, 0)):
    """A whole recording of `frames` frames (frame_codes, frame_row); planes hold codes / 1000 + k."""
    w = LayoutWriter(path, width, height, bits, planes=planes)
    for i in range(frames):
        codes = frame_codes(i, height, width, bits)
        w.append(codes, frame_row(i, phase), {name: codes.astype(np.float32) / 1000 + k
                                              for k, name in enumerate(planes)})
    w.close(complete)
    return path
