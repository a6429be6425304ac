#!/usr/bin/python3
"""polar_subscriber and polar_viewer against a real polard serving polar-fake-camera.

Run by CTest (client/CMakeLists.txt) as /usr/bin/python3 with POLAR_BUILD_DIR set; also
by hand: POLAR_BUILD_DIR=build /usr/bin/python3 client/python/tests/test_polar_subscriber.py
Exit status 0 passed, 1 failed, 77 (CTest's skip code) when nothing could run here (a
module or a built binary missing: the reason is printed)."""
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
PYTHON_DIR = HERE.parent
REPO = HERE.parents[2]
BUILD = Path(os.environ.get("POLAR_BUILD_DIR", REPO / "build"))
SKIP = 77
MODULES = ("zmq", "google.protobuf", "numpy", "cv2")
BINARIES = ("tests/polar-fake-camera", "daemon/polard", "client/polarctl")

sys.path.insert(0, str(PYTHON_DIR))
sys.path.insert(0, str(REPO / "bench"))
from bench_child import Child, start_fake_camera  # noqa: E402  (the one child-process wrapper of the benches and tests)


def missing_prerequisites():
    for m in MODULES:
        try:
            if importlib.util.find_spec(m) is None:
                return "Python module %r not importable by %s" % (m, sys.executable)
        except ModuleNotFoundError:
            return "Python module %r not importable by %s" % (m, sys.executable)
    for b in BINARIES:
        if not (BUILD / b).is_file():
            return "%s is not built (POLAR_BUILD_DIR=%s)" % (b, BUILD)
    return None


class DaemonFixture(unittest.TestCase):
    planes = "intensity,aolp,dolp,raw"
    dtype = "u16"
    security = ""  # a [security] group for polard's config (CurveDaemonTest)

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="polar-subscriber-test-")
        cls.serial = "PY%d" % (os.getpid() % 100000)
        cls.processes = []
        try:
            cls.start_camera()
            cls.start_daemon()
        except Exception:
            cls.tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        for p in reversed(cls.processes):
            p.close()
        cls.tmp.cleanup()

    @classmethod
    def start_camera(cls):
        argv = [str(BUILD / "tests/polar-fake-camera"), "--serial", cls.serial, "--fps", "10",
                "--width", "320", "--height", "256", "--pixel-format", "Mono12p"]
        cam, why = start_fake_camera(argv)
        if not cam:
            raise RuntimeError(why)
        cls.processes.append(cam)

    @classmethod
    def start_daemon(cls):
        config = Path(cls.tmp.name) / (cls.serial + ".conf")
        config.write_text("[camera]\nserial = %s\nlost_after_s = 1\n[demosaic]\nmethod = bilinear\nthreads = 2\n"
                          "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = %s\ndtype = %s\n"
                          "[control]\nendpoint = tcp://127.0.0.1:*\n%s" % (cls.serial, cls.planes, cls.dtype,
                                                                          cls.security))
        daemon = Child([str(BUILD / "daemon/polard"), "--config", str(config)])
        cls.processes.append(daemon)
        m = daemon.wait_for(r"publishing on (\S+), control on ([^\s,]+)", 30)
        if not m:
            raise RuntimeError("no endpoints in polard's output:\n" + daemon.output())
        if not daemon.wait_for("streaming", 30):
            raise RuntimeError("polard did not start streaming:\n" + daemon.output())
        cls.publish, cls.control = m.group(1), m.group(2)
        cls.daemon = daemon


class SubscriberTest(DaemonFixture):
    def test_frames_arrive_as_arrays_in_physical_units(self):
        import numpy as np
        import polar_subscriber
        with polar_subscriber.Subscriber(self.publish, self.serial, timeout=15) as sub:
            last = None
            for n, (header, planes) in enumerate(sub):
                self.assertEqual(header.camera_serial, self.serial)
                self.assertEqual(sorted(planes), ["aolp", "dolp", "intensity", "raw"])
                for name, values in planes.items():
                    self.assertEqual(values.shape, (256, 320), name)
                    self.assertEqual(values.dtype, np.float32, name)
                # u16 on the wire: the descriptors' scale/offset give the units of proto/README.md.
                self.assertGreaterEqual(planes["intensity"].min(), 0.0)
                self.assertLessEqual(planes["intensity"].max(), 2.0)
                self.assertGreaterEqual(planes["aolp"].min(), -np.pi / 2 - 1e-6)
                self.assertLess(planes["aolp"].max(), np.pi / 2)
                self.assertGreater(planes["dolp"].max(), 0.1, "the spheres scene is polarized")
                codes = planes["raw"] * float((1 << header.pixel_bits) - 1)
                self.assertLess(float(np.abs(codes - np.rint(codes)).max()), 1e-2, "raw is not sensor codes")
                if last is not None:
                    if header.sequence == last + 1:
                        self.assertIsNone(sub.last_gap)
                    else:  # a loaded machine may lose messages; then they must be reported
                        self.assertIsNotNone(sub.last_gap)
                        self.assertEqual(sub.last_gap.missing, header.sequence - last - 1)
                last = header.sequence
                if n == 3:
                    break
            self.assertEqual(sub.malformed, 0)

    def test_discovery_through_the_control_socket(self):
        import polar_subscriber
        endpoint, serial, planes = polar_subscriber.discover(self.control)
        self.assertEqual((endpoint, serial), (self.publish, self.serial))
        self.assertEqual(planes, ["intensity", "aolp", "dolp", "raw"])
        with polar_subscriber.Subscriber.from_control(self.control, timeout=15) as sub:
            header, planes = sub.receive()
            self.assertEqual(header.camera_serial, self.serial)

    def test_a_silent_endpoint_times_out_with_a_message(self):
        import polar_subscriber
        with polar_subscriber.Subscriber(self.publish, "NOSUCHCAMERA", timeout=0.5) as sub:
            with self.assertRaisesRegex(TimeoutError, "NOSUCHCAMERA/polar"):
                sub.receive()

    def test_viewer_writes_the_composite(self):
        import cv2
        import numpy as np
        out = Path(self.tmp.name) / "view.png"
        r = subprocess.run([sys.executable, str(PYTHON_DIR / "polar_viewer.py"), "--control", self.control,
                            "--frames", "2", "--no-window", "--output", str(out)],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("2 frame(s) shown", r.stdout)
        image = cv2.imread(str(out), cv2.IMREAD_COLOR)
        self.assertIsNotNone(image, "view.png does not decode")
        self.assertEqual(image.shape, (256, 320, 3))
        hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
        self.assertGreater(int(hsv[..., 1].max()), 25, "no saturation: DoLP did not reach the picture")
        self.assertGreater(len(np.unique(hsv[..., 0][hsv[..., 1] > 25])), 4, "AoLP hue does not vary")
        # The same picture as polarctl snapshot's composite.png (the scene is still and noiseless).
        snap = Path(self.tmp.name) / "snapshot"
        r = subprocess.run([str(BUILD / "client/polarctl"), "snapshot", "--endpoint", self.control, "-o", str(snap)],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        reference = cv2.imread(str(snap / "composite.png"), cv2.IMREAD_COLOR)
        diff = np.abs(image.astype(int) - reference.astype(int))
        self.assertLessEqual(int(np.percentile(diff, 99)), 3, "composite differs from polarctl's")

    def test_viewer_usage_errors(self):
        r = subprocess.run([sys.executable, str(PYTHON_DIR / "polar_viewer.py"), "--endpoint", self.publish],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--serial", r.stderr)


    def test_polarctl_record_output_is_what_training_reads(self):
        # docs/training.md: `polarctl record` frames, with ground truth added, are fine-tuning data.
        import cv2
        import numpy as np
        try:
            sys.path.insert(0, str(REPO))
            from training import recorded
        except ImportError as e:
            self.skipTest("training.recorded not importable: %s" % e)
        out = Path(self.tmp.name) / "recording"
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--endpoint", self.control, "-o", str(out),
                            "--frames", "2"], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for d in sorted(out.iterdir()):
            if d.is_dir():
                f = recorded.RecordedFrame(d)
                self.assertEqual((f.bits, f.phase, f.mosaic_path.name), (12, (0, 0), "mosaic.png"))
                m = recorded.read_mosaic(f.mosaic_path, f.bits)
                self.assertEqual(m.shape, (256, 320))
                codes = m * 4095.0
                self.assertLess(float(np.abs(codes - np.rint(codes)).max()), 1e-3)
                for name in ("truth_s0.tiff", "truth_aolp.tiff"):
                    self.assertTrue(cv2.imwrite(str(d / name), np.zeros_like(m)))
        ds = recorded.RecordedDataset(out, split="all")
        self.assertEqual(len(ds), 2)
        batch = ds.batch(np.random.default_rng(0), 2, 32, (0, 0))
        self.assertEqual(batch["mosaic"].shape, (2, 1, 32, 32))


class ConfidenceSubscriberTest(DaemonFixture):
    planes = "intensity,aolp,validity,aolp_sigma"
    dtype = "u16"

    def test_the_confidence_planes_arrive_as_bits_and_radians(self):
        import numpy as np
        import polar_subscriber
        with polar_subscriber.Subscriber(self.publish, self.serial, timeout=15) as sub:
            header, planes = next(iter(sub))
            self.assertEqual(sorted(planes), ["aolp", "aolp_sigma", "intensity", "validity"])
            # docs/confidence.md: the bits stay uint8 (always u8 on the wire); the sigma in radians.
            self.assertEqual(planes["validity"].dtype, np.uint8)
            self.assertLessEqual(int(planes["validity"].max()), 7)
            self.assertGreater(int((planes["validity"] == 0).sum()), 0)
            self.assertEqual(planes["aolp_sigma"].dtype, np.float32)
            self.assertGreaterEqual(float(planes["aolp_sigma"].min()), 0.0)
            self.assertLessEqual(float(planes["aolp_sigma"].max()), np.pi / np.sqrt(12) + 1e-4)


class CurveDaemonTest(DaemonFixture):
    """polard with [security]: keys made by `polarctl keygen`, the subscriber and viewer with and without them."""
    planes = "intensity,aolp,dolp"
    dtype = "f32"

    @classmethod
    def setUpClass(cls):
        cls.keys = tempfile.TemporaryDirectory(prefix="polar-subscriber-keys-")
        k = Path(cls.keys.name)
        for name in ("server", "alice", "viewer", "stranger"):
            r = subprocess.run([str(BUILD / "client/polarctl"), "keygen", str(k / name)], capture_output=True,
                               text=True, timeout=60)
            if r.returncode != 0:
                raise RuntimeError("polarctl keygen failed:\n" + r.stdout + r.stderr)
            setattr(cls, name, (str(k / (name + ".key")), str(k / (name + ".key_secret"))))
        public = {}
        for name in ("alice", "viewer"):
            text = Path(getattr(cls, name)[0]).read_text()
            public[name] = re.search(r'public-key = "(.{40})"', text).group(1)
        (k / "authorized_keys").write_text("read %s alice\nsubscribe %s viewer\n" % (public["alice"], public["viewer"]))
        cls.security = ("[security]\nserver_secret_key = %s\nauthorized_keys = %s\n"
                        % (cls.server[1], k / "authorized_keys"))
        super().setUpClass()

    @classmethod
    def tearDownClass(cls):
        super().tearDownClass()
        cls.keys.cleanup()

    def test_keys_receive_and_refusals_say_why(self):
        import polar_subscriber
        with polar_subscriber.Subscriber.from_control(self.control, timeout=15, server_key=self.server[0],
                                                      client_key=self.alice[1]) as sub:
            header, planes = sub.receive()
            self.assertEqual(header.camera_serial, self.serial)
            self.assertEqual(sorted(planes), ["aolp", "dolp", "intensity"])
        # A subscribe key receives the stream but may not ask for status.
        with polar_subscriber.Subscriber(self.publish, self.serial, timeout=15, server_key=self.server[0],
                                         client_key=self.viewer[1]) as sub:
            header, _ = sub.receive()
            self.assertEqual(header.camera_serial, self.serial)
        with self.assertRaisesRegex(polar_subscriber.PolarWireError,
                                    r"^polard at %s did not accept this key \(role read needed for status.*viewer"
                                    % re.escape(self.control)):
            polar_subscriber.discover(self.control, timeout=15, server_key=self.server[0], client_key=self.viewer[1])
        with polar_subscriber.Subscriber(self.publish, self.serial, timeout=15) as sub:
            with self.assertRaisesRegex(polar_subscriber.PolarWireError, "requires a CURVE key: pass --server-key"):
                sub.receive()
        with polar_subscriber.Subscriber(self.publish, self.serial, timeout=15, server_key=self.server[0],
                                         client_key=self.stranger[1]) as sub:
            with self.assertRaisesRegex(polar_subscriber.PolarWireError, "is not among its authorised keys"):
                sub.receive()

    def test_viewer_and_subscriber_commands_take_the_keys(self):
        out = Path(self.tmp.name) / "curve-view.png"
        r = subprocess.run([sys.executable, str(PYTHON_DIR / "polar_viewer.py"), "--control", self.control,
                            "--server-key", self.server[0], "--client-key", self.alice[1], "--frames", "1",
                            "--no-window", "--output", str(out)], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertTrue(out.is_file())
        r = subprocess.run([sys.executable, str(PYTHON_DIR / "polar_subscriber.py"), "--endpoint", self.publish,
                            "--serial", self.serial, "--count", "1", "--timeout", "15"],
                           capture_output=True, text=True, timeout=120, env=dict(os.environ, POLARCTL_CLIENT_KEY=""))
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("requires a CURVE key", r.stderr)
        r = subprocess.run([sys.executable, str(PYTHON_DIR / "polar_subscriber.py"), "--endpoint", self.publish,
                            "--serial", self.serial, "--count", "1", "--server-key", self.server[0]],
                           capture_output=True, text=True, timeout=120,
                           env=dict(os.environ, POLARCTL_CLIENT_KEY=self.viewer[1]))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("1 frame(s)", r.stdout)


class GapDetectorTest(unittest.TestCase):
    def test_gaps_restarts_and_first_message(self):
        import polar_subscriber
        pb, _ = polar_subscriber.load_protos()
        d = polar_subscriber.GapDetector()

        def h(start, seq):
            return pb.FrameHeader(publisher_start_ns=start, sequence=seq)

        self.assertIsNone(d.check("S/polar", h(1, 7)))  # first after subscribing: not a gap
        self.assertIsNone(d.check("S/polar", h(1, 8)))
        gap = d.check("S/polar", h(1, 11))
        self.assertEqual((gap.kind, gap.after_sequence, gap.sequence, gap.missing), ("lost", 8, 11, 2))
        self.assertEqual(d.check("S/polar", h(2, 1)).kind, "restarted")
        self.assertIsNone(d.check("S/polar", h(2, 2)))
        self.assertEqual(d.lost, 2)


def main():
    why = missing_prerequisites()
    if why:
        print("skipped: " + why)
        return SKIP
    result = unittest.main(module=__name__, exit=False, verbosity=2).result
    if not result.wasSuccessful():
        return 1
    return SKIP if result.testsRun and len(result.skipped) == result.testsRun else 0


if __name__ == "__main__":
    sys.exit(main())
