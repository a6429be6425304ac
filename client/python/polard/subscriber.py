"""Receive polard's published frames as numpy arrays (wire format: proto/README.md).

    from polard.subscriber import Subscriber      # old name: polar_subscriber (client/python)

    with Subscriber("tcp://127.0.0.1:5555", "21345678") as sub:
        for header, planes in sub:          # planes: {"intensity": array, "aolp": ..., ...}
            if sub.last_gap:
                print(sub.last_gap)          # messages lost before this one
            print(header.sequence, planes["dolp"].mean())

Arrays are float32 (height, width) in physical units (stored * scale + offset, as each
plane descriptor says): intensity = S0 in [0, 2], aolp in radians [-pi/2, pi/2), dolp in
[0, 1], s1/s2 in [-1, 1], raw = the mosaic normalised to [0, 1] (header.pixel_bits gives
the sensor codes: round(raw * (2**bits - 1))). Planes of kinds this module does not know
are skipped, as the wire format asks.

`discover(control_endpoint)` asks polard's control socket (a status request) for the
publish endpoint and camera serial, so `Subscriber.from_control("tcp://127.0.0.1:5556")`
needs nothing else.

A polard with [security] (CURVE, README "Remote access") needs keys:
`Subscriber(..., server_key="server.key", client_key="me.key_secret")` (also for
from_control and discover); the client key defaults to $POLARCTL_CLIENT_KEY, else
~/.config/polarctl/client.key_secret. A refused handshake raises PolarWireError at once
with polarctl's message (polard.curve).

The generated protobuf modules (polar/v1/frame_pb2.py, control_pb2.py) are found in this
order: the `proto_python` argument, $POLAR_PROTO_PYTHON_DIR, $POLAR_BUILD_DIR/proto/python,
the copy an installed package carries (polard/_proto, made by `pip install` with protoc),
build/proto/python of this checkout (all made by the CMake target polar_proto_python);
failing those, `protoc --python_out` from proto/ of this checkout into a temporary directory.

Needs Debian's python3-zmq, python3-protobuf and python3-numpy (/usr/bin/python3).
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import namedtuple
from pathlib import Path

import numpy as np
import zmq

from . import curve
from .curve import PolarWireError  # noqa: F401  (raised by this module too)

polar_curve = curve  # the name the module had beside polar_subscriber.py (polar_viewer uses it)
# client/python/polard/subscriber.py in a checkout; elsewhere (installed) it has no proto/ or build/.
REPO = Path(__file__).resolve().parents[3]
BUNDLED = Path(__file__).resolve().parent / "_proto"  # written into the wheel by backend/polard_backend.py
_generated = None  # temporary directory of protoc output, kept for the process' lifetime


def _importable(directory):
    return (Path(directory) / "polar" / "v1" / "frame_pb2.py").is_file()


def load_protos(proto_python=None):
    """Imports and returns (frame_pb2, control_pb2), generating them if needed."""
    global _generated
    candidates = [proto_python, os.environ.get("POLAR_PROTO_PYTHON_DIR")]
    if os.environ.get("POLAR_BUILD_DIR"):
        candidates.append(str(Path(os.environ["POLAR_BUILD_DIR"]) / "proto" / "python"))
    candidates.append(str(BUNDLED))
    candidates.append(str(REPO / "build" / "proto" / "python"))
    directory = next((c for c in candidates if c and _importable(c)), None)
    if directory is None:
        if proto_python:
            raise PolarWireError("%s holds no polar/v1/frame_pb2.py (build the CMake target polar_proto_python)"
                                 % proto_python)
        protoc = shutil.which("protoc")
        sources = REPO / "proto"
        if protoc is None or not (sources / "polar" / "v1" / "frame.proto").is_file():
            raise PolarWireError("cannot find the generated polar.v1 Python modules: build the CMake target "
                                 "polar_proto_python and set POLAR_PROTO_PYTHON_DIR=BUILD/proto/python "
                                 "(or install protobuf-compiler)")
        if _generated is None:
            _generated = tempfile.TemporaryDirectory(prefix="polar-proto-")
            protos = [str(sources / "polar" / "v1" / n) for n in ("frame.proto", "control.proto")]
            r = subprocess.run([protoc, "-I", str(sources), "--python_out=" + _generated.name] + protos,
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise PolarWireError("protoc failed: %s" % r.stderr.strip())
        directory = _generated.name
    if directory not in sys.path:
        sys.path.insert(0, directory)
    from polar.v1 import control_pb2, frame_pb2
    return frame_pb2, control_pb2


def plane_name(pb, kind):
    """PLANE_KIND_AOLP -> "aolp"; None for a kind this module does not know."""
    try:
        return pb.PlaneKind.Name(kind)[len("PLANE_KIND_"):].lower()
    except ValueError:
        return None


def decode_plane(pb, desc, part):
    """One plane part -> float32 array (height, width) of physical values (the VALIDITY plane:
    its uint8 bits)."""
    dtypes = {pb.PLANE_DTYPE_F32: np.dtype("<f4"), pb.PLANE_DTYPE_U16: np.dtype("<u2"),
              pb.PLANE_DTYPE_U8: np.dtype("u1")}
    dtype = dtypes.get(desc.dtype)
    if dtype is None:
        return None  # a newer dtype: skip the plane
    expected = desc.width * desc.height * dtype.itemsize
    if len(part) != expected or desc.byte_size != expected:
        raise PolarWireError("plane of %d bytes, its descriptor says %dx%d %s (byte_size %d)"
                             % (len(part), desc.width, desc.height, dtype, desc.byte_size))
    if desc.scale == 0:
        raise PolarWireError("plane descriptor with scale 0 (malformed)")
    stored = np.frombuffer(part, dtype=dtype).reshape(desc.height, desc.width)
    if desc.kind == pb.PLANE_KIND_VALIDITY:
        return stored.copy()  # the validity bits (docs/confidence.md) stay uint8
    if desc.dtype == pb.PLANE_DTYPE_F32 and desc.scale == 1 and desc.offset == 0:
        return stored.copy()  # own the memory: the ZeroMQ frame is released after the call
    return (stored * desc.scale + desc.offset).astype(np.float32)


Gap = namedtuple("Gap", "topic kind after_sequence sequence missing")
Gap.__str__ = lambda g: (
    "%s: %d message(s) lost between sequence %d and %d" % (g.topic, g.missing, g.after_sequence, g.sequence)
    if g.kind == "lost" else
    "%s: polard restarted (sequence %d after %d)" % (g.topic, g.sequence, g.after_sequence)
    if g.kind == "restarted" else
    "%s: sequence went back from %d to %d" % (g.topic, g.after_sequence, g.sequence))


class GapDetector:
    """proto/README.md §3: per topic, sequence = previous + 1 while publisher_start_ns stays."""

    def __init__(self):
        self.last = {}  # topic -> (publisher_start_ns, sequence)
        self.lost = 0

    def check(self, topic, header):
        """The Gap this message reveals, or None (first message, or in order)."""
        prev = self.last.get(topic)
        self.last[topic] = (header.publisher_start_ns, header.sequence)
        if prev is None:
            return None  # the first message after subscribing has no predecessor
        start, seq = prev
        if header.publisher_start_ns != start:
            return Gap(topic, "restarted", seq, header.sequence, 0)
        if header.sequence == seq + 1:
            return None
        if header.sequence > seq + 1:
            missing = header.sequence - seq - 1
            self.lost += missing
            return Gap(topic, "lost", seq, header.sequence, missing)
        return Gap(topic, "backwards", seq, header.sequence, 0)


def discover(control_endpoint, timeout=5.0, proto_python=None, server_key=None, client_key=None):
    """Asks polard (control socket, status request) -> (publish_endpoint, serial, plane names)."""
    frame_pb2, control_pb2 = load_protos(proto_python)
    curve = polar_curve.load_curve(server_key, client_key)
    ctx = zmq.Context()
    sock = ctx.socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    polar_curve.make_curve_client(sock, curve)
    watch = polar_curve.HandshakeWatch(ctx, sock, control_endpoint, curve)
    try:
        sock.connect(control_endpoint)
        request = control_pb2.Request(request_id=1, client="polard.subscriber")
        request.status.SetInParent()
        sock.send_multipart([b"", request.SerializeToString()])
        poller = zmq.Poller()
        poller.register(sock, zmq.POLLIN)
        poller.register(watch.socket, zmq.POLLIN)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            ready = dict(poller.poll(int(left * 1000) + 1)) if left > 0 else {}
            if not ready:
                raise PolarWireError("no answer from polard at %s within %g s: is it running, is the endpoint "
                                     "its [control] endpoint?" % (control_endpoint, timeout))
            if watch.socket in ready:
                watch.check()
            if sock in ready:
                parts = sock.recv_multipart()
                break
    finally:
        watch.close()
        sock.close()
        ctx.term()
    reply = control_pb2.Reply.FromString(parts[-1])
    if reply.HasField("error"):
        if reply.error.code == control_pb2.ERROR_CODE_PERMISSION_DENIED:
            raise PolarWireError("polard at %s did not accept this key (%s)" % (control_endpoint, reply.error.message))
        raise PolarWireError("polard refused the status request: %s" % reply.error.message)
    status = reply.status
    serial = status.camera.serial or next(
        (e.value for e in status.config.entries if e.section == "camera" and e.key == "serial"), "")
    endpoint = status.config.publish_endpoint
    host = endpoint[len("tcp://"):].rsplit(":", 1)[0] if endpoint.startswith("tcp://") else ""
    if host in ("0.0.0.0", "*", "[::]", "::") and control_endpoint.startswith("tcp://"):
        # Bound to every interface: reach it where the control socket was reached.
        endpoint = "tcp://%s:%s" % (control_endpoint[len("tcp://"):].rsplit(":", 1)[0], endpoint.rsplit(":", 1)[1])
    planes = [plane_name(frame_pb2, k) for k in status.config.planes]
    return endpoint, serial, planes


class Subscriber:
    """Frames of one camera's stream: iterate for (header, {plane name: float32 array}).

    endpoint: polard's [publish] endpoint; serial: the camera serial (topic "<serial>/<stream>").
    timeout:  seconds to wait for each message; TimeoutError after that (None: wait forever).
    After each message, `last_gap` is the Gap it revealed (or None); `gaps` lists them all
    and `lost` counts the messages lost in them. `malformed` counts messages skipped because
    their parts disagree with their header."""

    def __init__(self, endpoint, serial, stream="polar", timeout=10.0, receive_hwm=4, proto_python=None,
                 server_key=None, client_key=None):
        if "/" in serial or not serial:
            raise PolarWireError("serial %r: give the camera serial (non-empty, no '/')" % serial)
        self.pb, _ = load_protos(proto_python)
        curve = polar_curve.load_curve(server_key, client_key)
        self.endpoint = endpoint
        self.topic = "%s/%s" % (serial, stream)
        self.timeout = timeout
        self.gaps = []
        self.last_gap = None
        self.malformed = 0
        self._detector = GapDetector()
        self._ctx = zmq.Context()
        self._sock = self._ctx.socket(zmq.SUB)
        self._sock.setsockopt(zmq.LINGER, 0)
        self._sock.setsockopt(zmq.RCVHWM, receive_hwm)  # frames are large; overflow shows as gaps
        self._sock.setsockopt(zmq.SUBSCRIBE, self.topic.encode())
        polar_curve.make_curve_client(self._sock, curve)
        self._watch = polar_curve.HandshakeWatch(self._ctx, self._sock, endpoint, curve)  # before connect
        try:
            self._sock.connect(endpoint)
        except zmq.ZMQError as e:
            self.close()
            raise PolarWireError("publish endpoint %r: %s" % (endpoint, e))

    @classmethod
    def from_control(cls, control_endpoint, **kwargs):
        """Finds the publish endpoint and serial from polard's status (see discover)."""
        endpoint, serial, _ = discover(control_endpoint, proto_python=kwargs.get("proto_python"),
                                       server_key=kwargs.get("server_key"), client_key=kwargs.get("client_key"))
        return cls(endpoint, serial, **kwargs)

    @property
    def lost(self):
        return self._detector.lost

    def receive(self, timeout=-1):
        """The next frame: (header, planes). timeout in seconds (default: the constructor's)."""
        timeout = self.timeout if timeout == -1 else timeout
        poller = zmq.Poller()
        poller.register(self._sock, zmq.POLLIN)
        poller.register(self._watch.socket, zmq.POLLIN)
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            if deadline is None:
                ready = dict(poller.poll())
            else:
                left = deadline - time.monotonic()
                ready = dict(poller.poll(int(left * 1000) + 1)) if left > 0 else {}
            if not ready:
                raise TimeoutError("no frame on %s from %s within %g s (is polard streaming? "
                                   "polarctl status shows it)" % (self.topic, self.endpoint, timeout))
            if self._watch.socket in ready:
                self._watch.check()  # raises PolarWireError on a refused handshake
            if self._sock not in ready:
                continue
            parts = self._sock.recv_multipart(copy=False)
            # Byte-prefix subscription: "S/polar" also matches "S/polarX"; keep the exact topic.
            if bytes(parts[0].buffer) != self.topic.encode():
                continue
            header = self.pb.FrameHeader()
            try:
                if len(parts) < 2:
                    raise PolarWireError("no header part")
                header.ParseFromString(parts[1].bytes)
                if len(parts) - 2 != len(header.planes):
                    raise PolarWireError("%d plane descriptors but %d plane parts"
                                         % (len(header.planes), len(parts) - 2))
                planes = {}
                for desc, part in zip(header.planes, parts[2:]):
                    name = plane_name(self.pb, desc.kind)
                    values = decode_plane(self.pb, desc, part.buffer)
                    if name is not None and values is not None:
                        planes[name] = values
            except Exception:  # DecodeError, PolarWireError: skip it and count, as a service would
                self.malformed += 1
                continue
            self.last_gap = self._detector.check(self.topic, header)
            if self.last_gap:
                self.gaps.append(self.last_gap)
            return header, planes

    def __iter__(self):
        while True:
            yield self.receive()

    def close(self):
        if getattr(self, "_watch", None) is not None:
            self._watch.close()
            self._watch = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        self._ctx.term()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def main():
    import argparse
    p = argparse.ArgumentParser(description="Print one line per frame of polard's stream, with gaps.")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--control", metavar="URL", help="polard's control endpoint (finds the rest)")
    where.add_argument("--endpoint", metavar="URL", help="polard's publish endpoint (needs --serial)")
    p.add_argument("--serial", help="camera serial, with --endpoint")
    p.add_argument("--count", type=int, default=10, help="frames to receive (0: until Ctrl-C)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for each frame")
    polar_curve.add_key_arguments(p)
    a = p.parse_args()
    if a.endpoint and not a.serial:
        p.error("--endpoint needs --serial")
    keys = dict(server_key=a.server_key, client_key=a.client_key)
    try:
        sub = (Subscriber.from_control(a.control, timeout=a.timeout, **keys) if a.control
               else Subscriber(a.endpoint, a.serial, timeout=a.timeout, **keys))
        with sub:
            n = 0
            for header, planes in sub:
                if sub.last_gap:
                    print(sub.last_gap)
                print("seq %d frame %d %s" % (header.sequence, header.frame_id, " ".join(
                    "%s %dx%d mean %.4f" % (k, v.shape[1], v.shape[0], float(v.mean())) for k, v in planes.items())))
                n += 1
                if a.count and n >= a.count:
                    break
            print("%d frame(s), %d lost in %d gap(s), %d malformed"
                  % (n, sub.lost, sum(g.kind == "lost" for g in sub.gaps), sub.malformed))
    except (PolarWireError, TimeoutError) as e:
        print("polar_subscriber: %s" % e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
