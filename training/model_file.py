"""Reading and writing polard model files (proto/polar/v1/model.proto) from Python.

The Python protobuf module is generated from the repository's .proto at run time, so the
schema has one source of truth. Where it comes from, in this order:
  1. $POLAR_PROTO_PYTHON_DIR: a directory holding polar/v1/model_pb2.py (for example the
     one CMake generates, build-*/proto/python);
  2. $POLAR_BUILD_DIR/proto/python, when that holds it;
  3. `protoc --python_out` into a private cache directory ($POLAR_PROTO_CACHE_DIR, default
     a temporary directory of this process).
Reading checks what the engine's reader checks (magic, format version, dtype, sizes,
CRC-32, the exact tensor set of network_spec) and fails with a message naming the file
and the problem.
"""
import datetime
import importlib.util
import os
import shutil
import subprocess
import tempfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import network_spec

MAGIC = 0x4E444650  # "PFDN" little-endian
FORMAT_VERSION = 1
MAX_MODEL_FILE_BYTES = 64 << 20
REPO_ROOT = Path(__file__).resolve().parent.parent
PROTO_DIR = REPO_ROOT / "proto"

# Sensor filter angle at (x, y) of the IMX250MZR 2x2 cell: row 0 = 90 45, row 1 = 135 0.
SENSOR_CELL = {(0, 0): 90, (1, 0): 45, (0, 1): 135, (1, 1): 0}


class ModelFileError(Exception):
    pass


_pb2 = None
_cache_dir = None


def _load_module(path):
    spec = importlib.util.spec_from_file_location("polar_v1_model_pb2", str(path))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def model_pb2():
    """The generated polar.v1 model module (see the module docstring for where from)."""
    global _pb2, _cache_dir
    if _pb2 is not None:
        return _pb2
    candidates = []
    if os.environ.get("POLAR_PROTO_PYTHON_DIR"):
        candidates.append(Path(os.environ["POLAR_PROTO_PYTHON_DIR"]))
    if os.environ.get("POLAR_BUILD_DIR"):
        candidates.append(Path(os.environ["POLAR_BUILD_DIR"]) / "proto" / "python")
    for d in candidates:
        f = d / "polar" / "v1" / "model_pb2.py"
        if f.is_file():
            _pb2 = _load_module(f)
            return _pb2
    protoc = shutil.which("protoc")
    if protoc is None:
        raise ModelFileError("cannot generate the model-file schema module: protoc not found "
                             "(install protobuf-compiler, or set POLAR_PROTO_PYTHON_DIR to a "
                             "directory holding polar/v1/model_pb2.py)")
    out = os.environ.get("POLAR_PROTO_CACHE_DIR")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
    else:
        if _cache_dir is None:
            _cache_dir = tempfile.TemporaryDirectory(prefix="polar-proto-")
        out = _cache_dir.name
    proto = PROTO_DIR / "polar" / "v1" / "model.proto"
    r = subprocess.run([protoc, "-I", str(PROTO_DIR), "--python_out=" + out, str(proto)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise ModelFileError("protoc failed on %s: %s" % (proto, r.stderr.strip()))
    _pb2 = _load_module(Path(out) / "polar" / "v1" / "model_pb2.py")
    return _pb2


@dataclass
class Provenance:
    source: str = ""
    training_data: str = ""
    date: str = ""
    camera_serial: str = ""
    tool: str = ""
    notes: str = ""


@dataclass
class ModelFile:
    """A model in memory: Keras-layout tensors plus what the engine needs to interpret them."""
    name: str = ""
    tensors: dict = field(default_factory=dict)  # name -> float32 ndarray (Keras layout)
    input_scale: float = 1.0            # network input = input_scale * normalised pixel
    mosaic_phase: tuple = (0, 0)        # (dx, dy) of the layout relative to the sensor
    aolp_sign: int = 1                  # AoLP = aolp_sign * 0.5 * atan2(v, u)
    intensity_meaning: str = "s0"       # "s0" | "half_s0"
    provenance: Provenance = field(default_factory=Provenance)
    architecture: str = network_spec.ARCHITECTURE_ID
    architecture_version: int = network_spec.ARCHITECTURE_VERSION

    def intensity_to_s0(self):
        """Multiply the raw intensity output by this to get S0 in normalised units."""
        return (2.0 if self.intensity_meaning == "half_s0" else 1.0) / self.input_scale

    def cell_angles(self):
        dx, dy = self.mosaic_phase
        return [SENSOR_CELL[((x + dx) & 1, (y + dy) & 1)] for (x, y) in ((0, 0), (1, 0), (0, 1), (1, 1))]

    def validate(self):
        if self.architecture != network_spec.ARCHITECTURE_ID:
            raise ModelFileError("architecture '%s' is not supported (expected '%s')"
                                 % (self.architecture, network_spec.ARCHITECTURE_ID))
        if self.architecture_version != network_spec.ARCHITECTURE_VERSION:
            raise ModelFileError("architecture version %d is not supported (expected %d)"
                                 % (self.architecture_version, network_spec.ARCHITECTURE_VERSION))
        if not (np.isfinite(self.input_scale) and self.input_scale > 0):
            raise ModelFileError("input scale %r must be a finite number > 0" % self.input_scale)
        if self.aolp_sign not in (1, -1):
            raise ModelFileError("AoLP sign %r must be +1 or -1" % self.aolp_sign)
        if self.intensity_meaning not in ("s0", "half_s0"):
            raise ModelFileError("intensity meaning '%s' is not one of s0, half_s0" % self.intensity_meaning)
        expected = dict(network_spec.expected_tensors())
        for name in self.tensors:
            if name not in expected:
                raise ModelFileError("tensor '%s' is not part of architecture pfadn version 1" % name)
        for name, shape in expected.items():
            t = self.tensors.get(name)
            if t is None:
                raise ModelFileError("tensor '%s' is missing (expected shape %s)" % (name, list(shape)))
            if tuple(t.shape) != tuple(shape):
                raise ModelFileError("tensor '%s' has shape %s, expected %s" % (name, list(t.shape), list(shape)))
            if not np.all(np.isfinite(t)):
                raise ModelFileError("tensor '%s' has a non-finite value" % name)


def _phase_from_angles(angles, origin):
    for dy in (0, 1):
        for dx in (0, 1):
            m = ModelFile(mosaic_phase=(dx, dy))
            if m.cell_angles() == list(angles):
                return (dx, dy)
    raise ModelFileError("model file '%s': mosaic layout %s is not an IMX250MZR 2x2 cell" % (origin, list(angles)))


def parse_model(data, origin="<bytes>"):
    if len(data) > MAX_MODEL_FILE_BYTES:
        raise ModelFileError("model file '%s' is %d bytes, more than the limit" % (origin, len(data)))
    if len(data) < 5 or data[0] != 0x0D or int.from_bytes(data[1:5], "little") != MAGIC:
        raise ModelFileError("model file '%s' is not a polard model file (no PFDN magic)" % origin)
    pb = model_pb2()
    msg = pb.ModelFile()
    try:
        msg.ParseFromString(bytes(data))
    except Exception as e:  # protobuf raises DecodeError
        raise ModelFileError("model file '%s' is truncated or corrupted: %s" % (origin, e))
    if msg.format_version != FORMAT_VERSION:
        raise ModelFileError("model file '%s' has format version %d; this reads version %d"
                             % (origin, msg.format_version, FORMAT_VERSION))
    if not msg.HasField("input_scaling"):
        raise ModelFileError("model file '%s' has no input_scaling" % origin)
    meanings = {pb.MODEL_INTENSITY_MEANING_S0: "s0", pb.MODEL_INTENSITY_MEANING_HALF_S0: "half_s0"}
    if msg.intensity_meaning not in meanings:
        raise ModelFileError("model file '%s': intensity_meaning %d is not one of S0 (1), HALF_S0 (2)"
                             % (origin, msg.intensity_meaning))
    p = msg.provenance
    m = ModelFile(name=msg.name, input_scale=float(msg.input_scaling.scale),
                  mosaic_phase=_phase_from_angles(list(msg.mosaic_layout.cell_angles_deg), origin),
                  aolp_sign=int(msg.aolp_sign), intensity_meaning=meanings[msg.intensity_meaning],
                  provenance=Provenance(p.source, p.training_data, p.date, p.camera_serial, p.tool, p.notes),
                  architecture=msg.architecture, architecture_version=int(msg.architecture_version))
    for t in msg.tensors:
        if t.dtype != pb.MODEL_TENSOR_DTYPE_F32_LE:
            raise ModelFileError("model file '%s': tensor '%s' has dtype %d; only F32_LE (1)" % (origin, t.name, t.dtype))
        if t.name in m.tensors:
            raise ModelFileError("model file '%s': tensor '%s' appears more than once" % (origin, t.name))
        shape = tuple(int(d) for d in t.shape)
        count = int(np.prod(shape)) if shape else 1
        if len(t.data) != 4 * count:
            raise ModelFileError("model file '%s': tensor '%s' has %d data bytes, its shape needs %d"
                                 % (origin, t.name, len(t.data), 4 * count))
        if zlib.crc32(t.data) & 0xFFFFFFFF != t.crc32:
            raise ModelFileError("model file '%s': tensor '%s' fails its CRC-32 check" % (origin, t.name))
        m.tensors[t.name] = np.frombuffer(t.data, dtype="<f4").reshape(shape).astype(np.float32)
    try:
        m.validate()
    except ModelFileError as e:
        raise ModelFileError("model file '%s': %s" % (origin, e))
    return m


def load_model_file(path):
    path = str(path)
    size = os.path.getsize(path)
    if size > MAX_MODEL_FILE_BYTES:
        raise ModelFileError("model file '%s' is %d bytes, more than the limit" % (path, size))
    with open(path, "rb") as f:
        return parse_model(f.read(), path)


def serialize_model(m):
    m.validate()
    pb = model_pb2()
    msg = pb.ModelFile()
    msg.magic = MAGIC
    msg.format_version = FORMAT_VERSION
    msg.name = m.name
    msg.architecture = m.architecture
    msg.architecture_version = m.architecture_version
    msg.input_scaling.scale = float(m.input_scale)
    msg.mosaic_layout.cell_angles_deg.extend(m.cell_angles())
    msg.aolp_sign = int(m.aolp_sign)
    msg.intensity_meaning = (pb.MODEL_INTENSITY_MEANING_HALF_S0 if m.intensity_meaning == "half_s0"
                             else pb.MODEL_INTENSITY_MEANING_S0)
    p = m.provenance
    msg.provenance.source = p.source
    msg.provenance.training_data = p.training_data
    msg.provenance.date = p.date
    msg.provenance.camera_serial = p.camera_serial
    msg.provenance.tool = p.tool
    msg.provenance.notes = p.notes
    for name, _shape in network_spec.expected_tensors():
        t = np.ascontiguousarray(m.tensors[name], dtype="<f4")
        out = msg.tensors.add()
        out.name = name
        out.shape.extend(int(d) for d in t.shape)
        out.dtype = pb.MODEL_TENSOR_DTYPE_F32_LE
        out.data = t.tobytes()
        out.crc32 = zlib.crc32(out.data) & 0xFFFFFFFF
    return msg.SerializeToString()


def save_model_file(m, path):
    """Validates, serialises and writes atomically (temporary file, then rename)."""
    data = serialize_model(m)
    path = str(path)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def today():
    return datetime.date.today().isoformat()
