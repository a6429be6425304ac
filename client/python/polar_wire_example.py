#!/usr/bin/python3
"""Minimal polar.v1 subscriber: decodes polard's published messages (proto/README.md).

Each message is ZeroMQ multipart [topic][FrameHeader][plane]...; this prints a summary of
every header, min/mean/max of every plane in physical units, and reports sequence gaps.

    polar_wire_example.py --endpoint tcp://127.0.0.1:5555 --count 10 \
        --proto-python build/proto/python [--topic 21345678/]

The generated module polar/v1/frame_pb2.py comes from the CMake target polar_proto_python
(build/proto/python); pass that folder with --proto-python or put it on PYTHONPATH.
"""
import argparse
import sys

import numpy as np
import zmq


def import_frame_pb2(proto_python):
    if proto_python:
        sys.path.insert(0, proto_python)
    try:
        from polar.v1 import frame_pb2
    except ImportError as e:
        sys.exit(f"cannot import polar.v1.frame_pb2 ({e}): build the CMake target polar_proto_python "
                 "and pass --proto-python BUILD_DIR/proto/python or add that folder to PYTHONPATH")
    return frame_pb2


def plane_dtypes(pb):
    # Wire sample types: little-endian, whatever this host's byte order.
    return {pb.PLANE_DTYPE_F32: np.dtype("<f4"),
            pb.PLANE_DTYPE_U16: np.dtype("<u2"),
            pb.PLANE_DTYPE_U8: np.dtype("u1")}


def decode_plane(pb, desc, part):
    """One plane part -> float32 array (height, width) of physical values (stored*scale+offset)."""
    dtype = plane_dtypes(pb).get(desc.dtype)
    if dtype is None:
        raise ValueError(f"unknown dtype {desc.dtype}")
    expected = desc.width * desc.height * dtype.itemsize
    if desc.byte_size != expected or len(part) != expected:
        raise ValueError(f"plane of {len(part)} bytes, descriptor says byte_size={desc.byte_size}, "
                         f"{desc.width}x{desc.height} {dtype} needs {expected}")
    if desc.scale == 0:
        raise ValueError("descriptor has scale 0")
    stored = np.frombuffer(part, dtype=dtype).reshape(desc.height, desc.width)  # no copy
    if desc.dtype == pb.PLANE_DTYPE_F32 and desc.scale == 1 and desc.offset == 0:
        return stored
    return (stored * desc.scale + desc.offset).astype(np.float32)


def kind_name(pb, kind):
    try:
        return pb.PlaneKind.Name(kind).removeprefix("PLANE_KIND_").lower()
    except ValueError:
        return f"kind{kind}"  # a newer kind: still decodable, units unknown to us


def plane_stats(values):
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return "no finite values"
    return f"min={finite.min():.4f} mean={finite.mean():.4f} max={finite.max():.4f}"


class GapDetector:
    """Per topic: sequence must be previous+1 while publisher_start_ns stays the same."""

    def __init__(self):
        self.last = {}  # topic -> (publisher_start_ns, sequence)
        self.lost = 0

    def check(self, topic, header):
        prev = self.last.get(topic)
        self.last[topic] = (header.publisher_start_ns, header.sequence)
        if prev is None:
            return None
        start, seq = prev
        if header.publisher_start_ns != start:
            return "publisher restarted"
        if header.sequence == seq + 1:
            return None
        if header.sequence > seq + 1:
            missing = header.sequence - seq - 1
            self.lost += missing
            return f"GAP: {missing} message(s) lost after sequence {seq}"
        return f"sequence went back from {seq} to {header.sequence}"


def summarize(pb, topic, header):
    drops = sum(f[1] for f in header.drops.ListFields())
    phase = header.mosaic_phase
    return (f"{topic} seq={header.sequence} frame_id={header.frame_id} "
            f"device_ts={header.timestamp_ns} latency={header.processing_latency_ns / 1e6:.2f}ms "
            f"{header.roi.width}x{header.roi.height} {header.pixel_format or '?'} "
            f"phase={phase.dx},{phase.dy} method={header.demosaic.method or '?'} "
            f"exposure={header.exposure_us:g}us gain={header.gain_db:g}dB daemon_drops={drops}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--endpoint", default="tcp://127.0.0.1:5555", help="polard [publish] endpoint")
    parser.add_argument("--count", type=int, default=10, help="messages to receive; 0: until Ctrl-C")
    parser.add_argument("--topic", default="",
                        help="topic prefix, e.g. 'SERIAL/' (keep the slash: '123' also matches '1234/...')")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for each message")
    parser.add_argument("--proto-python", metavar="DIR", help="folder holding polar/v1/frame_pb2.py")
    args = parser.parse_args()
    pb = import_frame_pb2(args.proto_python)

    ctx = zmq.Context()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.RCVHWM, 8)  # frames are large: keep few queued; overflow shows as gaps
    sub.setsockopt(zmq.RCVTIMEO, int(args.timeout * 1000))
    sub.setsockopt(zmq.SUBSCRIBE, args.topic.encode())
    sub.connect(args.endpoint)

    gaps = GapDetector()
    received = malformed = 0
    status = 0
    try:
        while args.count == 0 or received < args.count:
            try:
                parts = sub.recv_multipart(copy=False)
            except zmq.Again:
                print(f"no message within {args.timeout:g} s from {args.endpoint}", file=sys.stderr)
                status = 1
                break
            topic = bytes(parts[0].buffer).decode("utf-8", "replace")
            header = pb.FrameHeader()
            try:
                if len(parts) < 2:
                    raise ValueError("no header part")
                header.ParseFromString(parts[1].bytes)
                if len(parts) - 2 != len(header.planes):
                    raise ValueError(f"{len(header.planes)} plane descriptors but {len(parts) - 2} plane parts")
                planes = [(desc, decode_plane(pb, desc, part.buffer))
                          for desc, part in zip(header.planes, parts[2:])]
            except Exception as e:  # DecodeError, ValueError: count and go on, as a service would
                malformed += 1
                print(f"{topic}: malformed message: {e}", file=sys.stderr)
                continue
            received += 1
            gap = gaps.check(topic, header)
            if gap:
                print(f"{topic}: {gap}")
            print(summarize(pb, topic, header))
            for desc, values in planes:
                dtype = pb.PlaneDtype.Name(desc.dtype).removeprefix("PLANE_DTYPE_").lower()
                print(f"  {kind_name(pb, desc.kind):9s} {dtype:3s} {desc.width}x{desc.height} {plane_stats(values)}")
    except KeyboardInterrupt:
        pass
    finally:
        sub.close()
        ctx.term()
    print(f"received {received} message(s), {gaps.lost} lost in gaps, {malformed} malformed")
    return status


if __name__ == "__main__":
    sys.exit(main())
