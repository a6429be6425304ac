#!/usr/bin/python3
"""Writes the seed corpora fuzz/corpus/<target>/seed-* (docs/fuzzing.md): small inputs
made here, one per shape a parser distinguishes, valid ones and near misses. Run from the
repository root with Debian's python3 (protobuf, OpenCV, numpy): fuzz/make_seeds.py
Inputs kept from crashes (regression-*) are not touched."""
import os
import subprocess
import sys
import tempfile
import zlib

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "fuzz", "corpus")

tmp = tempfile.mkdtemp()
subprocess.run(["protoc", "-I" + os.path.join(ROOT, "proto"), "--python_out=" + tmp,
                os.path.join(ROOT, "proto/polar/v1/control.proto"),
                os.path.join(ROOT, "proto/polar/v1/frame.proto"),
                os.path.join(ROOT, "proto/polar/v1/model.proto")], check=True)
sys.path.insert(0, tmp)
from polar.v1 import control_pb2, model_pb2  # noqa: E402


def write(target, name, data):
    folder = os.path.join(CORPUS, target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "seed-" + name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# control_request_fuzz: a Request part's bytes.
def request(**kw):
    r = control_pb2.Request(request_id=7, client="polarctl seed")
    for k, v in kw.items():
        getattr(r, k).CopyFrom(v)
    return r.SerializeToString()


R = control_pb2
write("control_request_fuzz", "status", request(status=R.StatusRequest()))
write("control_request_fuzz", "snapshot-default", request(snapshot=R.SnapshotRequest()))
write("control_request_fuzz", "snapshot-planes", request(snapshot=R.SnapshotRequest(planes=[6, 1, 2, 3, 4, 5], timeout_ms=15000)))
write("control_request_fuzz", "snapshot-twice", request(snapshot=R.SnapshotRequest(planes=[2, 2], timeout_ms=40000)))
write("control_request_fuzz", "get", request(get_feature=R.GetFeatureRequest(names=["ExposureTime", "Gain", "DeviceTemperature"])))
write("control_request_fuzz", "get-bad-name", request(get_feature=R.GetFeatureRequest(names=["9x", ""])))
write("control_request_fuzz", "set-float", request(set_feature=R.SetFeatureRequest(name="ExposureTime", value=R.FeatureValue(float_value=8000.0))))
write("control_request_fuzz", "set-int", request(set_feature=R.SetFeatureRequest(name="Width", value=R.FeatureValue(int_value=1224))))
write("control_request_fuzz", "set-bool", request(set_feature=R.SetFeatureRequest(name="ReverseX", value=R.FeatureValue(bool_value=True))))
write("control_request_fuzz", "set-string", request(set_feature=R.SetFeatureRequest(name="PixelFormat", value=R.FeatureValue(string_value="Mono12p"))))
write("control_request_fuzz", "set-nan", request(set_feature=R.SetFeatureRequest(name="Gain", value=R.FeatureValue(float_value=float("nan")))))
write("control_request_fuzz", "reload", request(reload_config=R.ReloadConfigRequest(dry_run=True)))
write("control_request_fuzz", "trigger-header-only", request(trigger=R.TriggerRequest(trigger_id=9, header_only=True)))
write("control_request_fuzz", "trigger-at", request(trigger=R.TriggerRequest(planes=[1, 6], at_host_ns=1797000000000000000, timeout_ms=3000)))
write("control_request_fuzz", "trigger-both", request(trigger=R.TriggerRequest(planes=[2], header_only=True, timeout_ms=30001)))
write("control_request_fuzz", "no-body", control_pb2.Request(request_id=3).SerializeToString())

# daemon_config_fuzz: key-file text.
with open(os.path.join(ROOT, "config", "polard.conf.example")) as f:
    write("daemon_config_fuzz", "example", f.read())
write("daemon_config_fuzz", "minimal", "[camera]\nserial = 22334455\n")
write("daemon_config_fuzz", "full", """[camera]
serial = CAM-01.a
pixel_format = Mono12p
exposure_us = 8000.5
gain_db = 0
frame_rate = 30
width = 1224
height = 1024
offset_x = 8
offset_y = 4
reverse_x = true
reverse_y = false
packet_size = 8192
buffers = 16
lost_after_s = 2.5
reconnect_max_backoff_s = 4

[demosaic]
method = pfadn
model = /usr/share/polard/models/pfadn-default.pfadn
threads = 2
tile = 256
queue_depth = 2
drop_policy = newest

[publish]
endpoint = tcp://127.0.0.1:5555,ipc:///run/polard/s.pub
planes = intensity,aolp,dolp,s1,s2,raw
dtype = u16
send_hwm = 8
preview_downscale = 4

[control]
endpoint = tcp://*:5556
max_request_bytes = 4096

[log]
level = debug
""")
write("daemon_config_fuzz", "trigger-hardware", "[camera]\nserial = T1\ntrigger = hardware\ntrigger_source = Line2\n"
      "trigger_activation = FallingEdge\ntrigger_delay_us = 1500\n")
write("daemon_config_fuzz", "trigger-near-misses", "[camera]\nserial = T2\ntrigger = soft\ntrigger_source = Line9\n"
      "trigger_delay_us = 1e8\n")
write("daemon_config_fuzz", "near-misses", "# comment\n[camera]\nserial = 1\nframe_rate = 0x10\nbuffers = 8 8\n[camera]\nserial = 2\n")
write("daemon_config_fuzz", "http", "[camera]\nserial = W\n[http]\nendpoint = [::1]:8080\ntls_certificate = /c.pem\n"
      "tls_key = /k.pem\ntoken_file = /t\nmax_viewers = 4\nview_fps = 0.5\nview_downscale = 2\njpeg_quality = 10\n"
      "stall_timeout_s = 300\n")
write("daemon_config_fuzz", "confidence", "[camera]\nserial = C\n[publish]\nplanes = intensity,aolp,validity,aolp_sigma\n"
      "[confidence]\nfull_well_electrons = 2636\nread_noise_electrons = 3\nsaturation = 0.98\ns0_floor = 0.02\n"
      "dolp_floor = 0.01\nunpolarised_sigmas = 3\n")
write("daemon_config_fuzz", "bad-endpoint", "[camera]\nserial = x\n[publish]\nendpoint = tcp://nohost:abc\n[control]\nendpoint = tcp://999.1.1.1:5\n")

# model_file_fuzz: a model of the right architecture with all-zero weights (the shapes of
# models/pfadn-default.pfadn, none of its values), and small near misses.
m = model_pb2.ModelFile()
with open(os.path.join(ROOT, "models", "pfadn-default.pfadn"), "rb") as f:
    m.ParseFromString(f.read())
m.name = "fuzz seed"
m.provenance.Clear()
m.provenance.tool = "fuzz/make_seeds.py"
for t in m.tensors:
    t.data = bytes(len(t.data))
    t.crc32 = zlib.crc32(t.data)
write("model_file_fuzz", "zero-model", m.SerializeToString())
small = model_pb2.ModelFile()
small.CopyFrom(m)
del small.tensors[:]
t = small.tensors.add(name="conv", shape=[2, 2], dtype=1, data=bytes(16))
t.crc32 = zlib.crc32(t.data)
write("model_file_fuzz", "one-tensor", small.SerializeToString())
head = model_pb2.ModelFile(magic=0x4E444650, format_version=1, name="x", architecture=m.architecture,
                           architecture_version=m.architecture_version)
write("model_file_fuzz", "header-only", head.SerializeToString())
write("model_file_fuzz", "magic-only", b"\x0d" + (0x4E444650).to_bytes(4, "little"))


# mosaic_file_fuzz: one byte that picks the declared bits (fuzz/mosaic_file_fuzz.cpp),
# then a small PNG or TIFF.
def image(ext, img):
    ok, buf = cv2.imencode(ext, img)
    assert ok
    return buf.tobytes()


rng = np.random.default_rng(22)
bits_file = b"\x01"  # bits 0: the container's full scale
write("mosaic_file_fuzz", "png8", bits_file + image(".png", rng.integers(0, 256, (4, 6), dtype=np.uint8)))
write("mosaic_file_fuzz", "png16-12bit", b"\x0d" + image(".png", rng.integers(0, 4096, (4, 4), dtype=np.uint16)))
write("mosaic_file_fuzz", "png-colour", bits_file + image(".png", rng.integers(0, 256, (2, 2, 3), dtype=np.uint8)))
write("mosaic_file_fuzz", "png-odd", bits_file + image(".png", rng.integers(0, 256, (3, 5), dtype=np.uint8)))
write("mosaic_file_fuzz", "tiff16", bits_file + image(".tiff", rng.integers(0, 65536, (4, 4), dtype=np.uint16)))
write("mosaic_file_fuzz", "tiff-float", bits_file + image(".tiff", rng.random((4, 4), dtype=np.float32)))
write("mosaic_file_fuzz", "tiff8", b"\x09" + image(".tiff", rng.integers(0, 256, (2, 2), dtype=np.uint8)))
big_endian = b"MM\x00\x2a\x00\x00\x00\x08\x00\x02" + b"\x01\x00\x00\x03\x00\x00\x00\x01\x00\x04\x00\x00" \
    + b"\x01\x01\x00\x04\x00\x00\x00\x01\x00\x00\x00\x04" + b"\x00\x00\x00\x00"
write("mosaic_file_fuzz", "tiff-be-header", bits_file + big_endian)

# web_query_fuzz: an Authorization header value, a newline, a URL's query string.
write("web_query_fuzz", "pixel", "Bearer 0123456789abcdef0123456789abcdef\nx=12&y=34")
write("web_query_fuzz", "view-token", "\nview=aolp&token=abc")
write("web_query_fuzz", "key-twice", "bearer\t tok+en \nx=1&x=2")
write("web_query_fuzz", "bad-escape", "Basic dXNlcjpwYXNz\nview=%zz")
write("web_query_fuzz", "near-miss", "  BEARER t\nx=-1&y=9999999999999999999999&z")
write("web_query_fuzz", "extra-key", "\nview=composite&fps=5")
write("web_query_fuzz", "encoded", "Bearer\nx=%30&y=+1&view=%64olp")

# lcd_screen_file_fuzz: the fake camera's screen.txt (tests/fake-camera/README.md).
SCREEN = "polard-lcd-screen 1\nversion %s\nimage %s\nhomography %s\n"
write("lcd_screen_file_fuzz", "valid", SCREEN % ("7", "image-003.png", "1.2 0.1 1040 -0.05 1.1 840 1e-05 0 1"))
write("lcd_screen_file_fuzz", "crlf-no-final-newline",
      (SCREEN % ("18446744073709551615", "b.png", "1 0 0 0 1 0 0 0 1")).replace("\n", "\r\n").rstrip())
write("lcd_screen_file_fuzz", "singular", SCREEN % ("1", "a.png", "1 2 3 2 4 6 0 0 1"))
write("lcd_screen_file_fuzz", "eight-numbers", SCREEN % ("1", "a.png", "1 0 0 0 1 0 0 0"))
write("lcd_screen_file_fuzz", "dot-name", SCREEN % ("2", ".hidden.png", "1 0 0 0 1 0 0 0 1"))
write("lcd_screen_file_fuzz", "path-name", SCREEN % ("2", "../x.png", "1 0 0 0 1 0 0 0 1"))
write("lcd_screen_file_fuzz", "nan", SCREEN % ("3", "a.png", "nan 0 0 0 1 0 0 0 1"))
write("lcd_screen_file_fuzz", "negative-version", SCREEN % ("-1", "a.png", "1 0 0 0 1 0 0 0 1"))
write("lcd_screen_file_fuzz", "fifth-line", SCREEN % ("4", "a.png", "1 0 0 0 1 0 0 0 1") + "extra\n")
print("seeds written under", CORPUS)
