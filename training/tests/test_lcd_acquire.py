"""lcd-acquire (issue 21): the simulated pose plan, the simulated screen's protocol (writer side,
against a reader written here), the real window (under Xvfb, its pixels read back from Xvfb's
framebuffer), the polard client, and the command end to end against polard + polar-fake-camera.

The processes run in a private network namespace when this process may make one (root; as
CTest's other camera tests do with `unshare -n`), else on the shared loopback, where
bench_child.start_fake_camera waits for 127.0.0.1:3956 to be free. With a fake camera that has
`--scene lcd` the end-to-end test checks the detected board against the planned pose; before
that, a reader here plays the camera's side of the screen protocol over a camera showing its
spheres scene (the board is then not detected, and every pose must say so);
POLAR_LCD_TEST_EMULATE_SCREEN=1 runs that variant with any fake camera.

Run: POLAR_BUILD_DIR=build /usr/bin/python3 training/tests/run_module.py lcd_acquire"""
import ctypes
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))
from training.lcd import displays, poses, session as sess  # noqa: E402
from training.lcd import acquire, polard_control  # noqa: E402

BUILD = Path(os.environ.get("POLAR_BUILD_DIR", REPO / "build"))
FAKE_CAMERA = BUILD / "tests/polar-fake-camera"
POLARD = BUILD / "daemon/polard"
POLARCTL = BUILD / "client/polarctl"
PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
WINDOW = (0, 0, 640, 512)


def fake_camera_has_lcd():
    if not FAKE_CAMERA.is_file():
        return False
    r = subprocess.run([str(FAKE_CAMERA), "--help"], capture_output=True, text=True, timeout=20)
    return "--lcd-screen" in r.stdout + r.stderr


_NETNS = None


def private_network():
    """Moves this process into a new network namespace with lo up (once); True if it did."""
    global _NETNS
    if _NETNS is None:
        _NETNS = False
        if os.geteuid() == 0 and shutil.which("ip"):
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.unshare(0x40000000) == 0:  # CLONE_NEWNET
                _NETNS = subprocess.run(["ip", "link", "set", "lo", "up"]).returncode == 0
    return _NETNS


def start_polard(root, serial, processes):
    """polard for camera `serial` (bilinear, ephemeral ports), config in `root`; appended to
    `processes` before it is waited for, so the caller's teardown closes it. (Child, control
    endpoint) once it streams; RuntimeError with its output otherwise."""
    from bench_child import Child
    config = Path(root) / (serial + ".conf")
    config.write_text("[camera]\nserial = %s\nlost_after_s = 2\n[demosaic]\nmethod = bilinear\nthreads = 2\n"
                      "[publish]\nendpoint = tcp://127.0.0.1:*\n[control]\nendpoint = tcp://127.0.0.1:*\n" % serial)
    daemon = Child([str(POLARD), "--config", str(config)])
    processes.append(daemon)
    m = daemon.wait_for(r"control on ([^\s,]+)", 30)
    if not m or not daemon.wait_for("streaming", 30):
        raise RuntimeError("polard did not start streaming:\n" + daemon.output())
    return daemon, m.group(1)


class PosePlanTest(unittest.TestCase):
    SCREEN = (960, 600)

    def plan(self, count=12, seed=3, **kw):
        return poses.plan_poses(count, self.SCREEN, WINDOW, seed, **kw)

    def test_rolls_cover_0_to_180(self):
        for count in (12, 5, 30):
            rolls = sorted(p.roll_deg for p in self.plan(count))
            self.assertTrue(all(0 <= r < 180 for r in rolls))
            # one pose in each of `count` equal strata of [0, 180): gaps (with the wrap) below two strata
            strata = [int(r // (180.0 / count)) for r in rolls]
            self.assertEqual(strata, list(range(count)))
            gaps = np.diff(rolls + [rolls[0] + 180])
            self.assertLess(gaps.max(), 2 * 180.0 / count)

    def test_tilt_up_to_20_deg(self):
        plan = self.plan(12)
        tilts = [p.tilt_deg for p in plan]
        self.assertLessEqual(max(tilts), 20.0 + 1e-9)
        self.assertGreaterEqual(max(tilts), 20.0 - 1e-9, "some poses at the full tilt")
        self.assertLess(min(tilts), 15.0, "and some less tilted")
        focal = 1.4 * max(WINDOW[2:])
        for p in plan:  # the homography images a plane tilted as planned (a real pinhole pose)
            self.assertAlmostEqual(poses.tilt_of(p.homography, WINDOW, focal), p.tilt_deg, places=6)

    def test_screen_inside_the_window(self):
        for seed in range(5):
            for p in self.plan(12, seed):
                c = p.corners(self.SCREEN)
                self.assertTrue(np.all(c >= 12 - 1e-6) and np.all(c[:, 0] <= 640 - 12 + 1e-6)
                                and np.all(c[:, 1] <= 512 - 12 + 1e-6), (seed, p.index, c))
                extent = max(np.ptp(c[:, 0]) / 640, np.ptp(c[:, 1]) / 512)
                self.assertTrue(0.69 <= extent <= 0.91, extent)

    def test_window_offset_and_conventions(self):
        # the window at an offset: the same poses, moved with it (full-sensor coordinates)
        a = poses.plan_poses(4, self.SCREEN, WINDOW, 1)
        b = poses.plan_poses(4, self.SCREEN, (100, 40, 640, 512), 1)
        for p, q in zip(a, b):
            np.testing.assert_allclose(q.corners(self.SCREEN), p.corners(self.SCREEN) + [100, 40], atol=1e-6)
        # no mirror: screen +u, +v map to a right-handed image (positive Jacobian determinant)
        for p in a:
            H = p.homography
            u, v = 480.0, 300.0
            w = H[2] @ [u, v, 1]
            J = (H[:2, :2] * w - np.outer(H[:2] @ [u, v, 1], H[2, :2])) / w ** 2
            self.assertGreater(np.linalg.det(J), 0)

    def test_seeded(self):
        a = [p.homography for p in self.plan(6, 11)]
        b = [p.homography for p in self.plan(6, 11)]
        c = [p.homography for p in self.plan(6, 12)]
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
        self.assertFalse(all(np.allclose(x, y) for x, y in zip(a, c)))

    def test_bad_options_named(self):
        with self.assertRaisesRegex(poses.PosePlanError, r"--poses 0: accepted 1\.\.1000"):
            poses.plan_poses(0, self.SCREEN, WINDOW, 0)
        with self.assertRaisesRegex(poses.PosePlanError, r"window 32x512"):
            poses.plan_poses(3, self.SCREEN, (0, 0, 32, 512), 0)


class ScreenReader:
    """The camera's side of the simulated-screen protocol, for the tests: polls DIR/screen.txt,
    checks every line as tests/fake-camera/README.md says, and acknowledges each new version in shown.txt with
    the frame id `frame_for(version)` after `delay_s`. Every parsed state is in `states`."""

    def __init__(self, directory, frame_for, delay_s=0.05):
        self.dir = Path(directory)
        self.frame_for = frame_for
        self.delay_s = delay_s
        self.states = []
        self.errors = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def loop(self):
        last = None
        while not self.stop.is_set():
            path = self.dir / "screen.txt"
            try:
                st = path.stat()
                key = (st.st_ino, st.st_size, st.st_mtime_ns)
            except FileNotFoundError:
                key = None
            if key is not None and key != last:
                last = key
                try:
                    self.accept(path.read_text())
                except Exception as e:  # recorded; the test fails on it
                    self.errors.append(repr(e))
            time.sleep(0.005)

    def accept(self, text):
        lines = text.split("\n")
        assert lines[0] == "polard-lcd-screen 1", lines[0]
        assert lines[-1] == "", "ends with a newline"
        fields = dict(line.split(" ", 1) for line in lines[1:-1])
        assert sorted(fields) == ["homography", "image", "version"], fields
        version = int(fields["version"])
        assert re.fullmatch(r"[A-Za-z0-9._-]+", fields["image"]) and not fields["image"].startswith(".")
        if self.states:
            assert version > self.states[-1]["version"], "versions grow"
        h = [float(x) for x in fields["homography"].split(" ")]
        assert len(h) == 9 and all(math.isfinite(x) for x in h)
        img = cv2.imread(str(self.dir / fields["image"]), cv2.IMREAD_UNCHANGED)
        assert img is not None and img.ndim == 2 and img.dtype in (np.uint8, np.uint16), fields["image"]
        assert not list(self.dir.glob("*.tmp")), "no temporary file left when screen.txt appears"
        time.sleep(self.delay_s)
        frame = self.frame_for(version)
        self.states.append({"version": version, "image": img, "homography": np.array(h).reshape(3, 3),
                            "frame_id": frame})
        tmp = self.dir / "shown.txt.tmp"
        tmp.write_text("polard-lcd-shown 1\nversion %d\nframe_id %d\n" % (version, frame))
        os.replace(tmp, self.dir / "shown.txt")

    def close(self):
        self.stop.set()
        self.thread.join(5)


class FakeCameraScreenTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="lcd-screen-")
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_protocol(self):
        reader = ScreenReader(self.dir, lambda v: 65530 + 3 * v)
        try:
            screen = displays.FakeCameraScreen(self.dir, (64, 40))
            H = np.array([[2.0, 0.1, 30], [-0.1, 2.0, 20], [1e-4, 0, 1]])
            screen.set_pose(H)
            rng = np.random.default_rng(5)
            shown = []
            for k, label in enumerate(("board", "image", "black")):
                img = rng.integers(0, 256, (40, 64), dtype=np.uint8)
                frame = screen.show(img, label)
                shown.append(img)
                self.assertEqual(frame, 65530 + 3 * (k + 1))
                self.assertTrue((self.dir / ("v%06d-%s.png" % (k + 1, label))).is_file())
            self.assertEqual(reader.errors, [])
            self.assertEqual([s["version"] for s in reader.states], [1, 2, 3])
            for s, img in zip(reader.states, shown):
                np.testing.assert_array_equal(s["image"], img)
                np.testing.assert_array_equal(s["homography"], H)  # %.17g: exact
            # the earlier images are removed once a later one is acknowledged
            self.assertEqual(sorted(p.name for p in self.dir.glob("*.png")), ["v000003-black.png"])
            # a new writer on the same directory continues above every earlier version
            again = displays.FakeCameraScreen(self.dir, (64, 40))
            again.set_pose(H)
            again.show(shown[0], "board")
            self.assertEqual(reader.states[-1]["version"], 4)
            self.assertEqual(reader.errors, [])
        finally:
            reader.close()

    def test_no_acknowledgement_is_an_error(self):
        screen = displays.FakeCameraScreen(self.dir, (32, 32), timeout_s=0.3)
        screen.set_pose(np.eye(3))
        with self.assertRaisesRegex(displays.DisplayError, r"did not acknowledge screen version 1 .*--scene lcd "
                                    r"--lcd-screen"):
            screen.show(np.zeros((32, 32), np.uint8), "black")

    def test_bad_inputs(self):
        with self.assertRaisesRegex(displays.DisplayError, r"--simulate-screen .*: not a directory"):
            displays.FakeCameraScreen(self.dir / "missing", (32, 32))
        screen = displays.FakeCameraScreen(self.dir, (32, 32), timeout_s=0.1)
        with self.assertRaisesRegex(displays.DisplayError, "before set_pose"):
            screen.show(np.zeros((32, 32), np.uint8))
        with self.assertRaisesRegex(displays.DisplayError, "homography .* 9 finite"):
            screen.set_pose([[1, 0, 0], [0, 1, 0], [0, 0, float("nan")]])
        screen.set_pose(np.eye(3))
        with self.assertRaisesRegex(displays.DisplayError, r"shown image is 16x32; the screen is 32x32"):
            screen.show(np.zeros((32, 16), np.uint8))
        with self.assertRaisesRegex(displays.DisplayError, r"label 'a b'"):
            screen.show(np.zeros((32, 32), np.uint8), "a b")

    def test_frame_ids_modulo_65536(self):
        f = polard_control.frame_at_or_after
        self.assertTrue(f(10, 10))
        self.assertTrue(f(11, 10))
        self.assertFalse(f(9, 10))
        self.assertTrue(f(3, 65530))        # wrapped: after
        self.assertFalse(f(65530, 3))       # before
        self.assertTrue(f(10 + 32767, 10))
        self.assertFalse(f(10 + 32768, 10))


class OptionsTest(unittest.TestCase):
    def test_sim_settings(self):
        d = acquire.parse_sim_settings('{"alpha_deg": 30, "gamma": 2.2, "polariser_offsets_deg": [0, 1, -1, 0.5],'
                                       ' "crosstalk": 0.02, "noise": true}')
        self.assertEqual(d["alpha_deg"], 30.0)
        self.assertEqual(d["polariser_offsets_deg"], [0.0, 1.0, -1.0, 0.5])
        for text, pattern in (('{"alfa": 1}', r"unknown key 'alfa'; accepted: alpha_deg, gamma"),
                              ('{"gamma": -1}', r"gamma is -1; accepted: float in \[0.1, 10\]"),
                              ('{"polariser_offsets_deg": [1, 2]}', r"accepted: 4 numbers"),
                              ('{"noise": 1}', r"noise is 1; accepted: true or false"),
                              ('[1]', r"not a JSON object"), ('{', r"not JSON")):
            with self.assertRaisesRegex(acquire.AcquireError, pattern):
                acquire.parse_sim_settings(text)

    def test_s0_box_is_phase_independent(self):
        rng = np.random.default_rng(2)
        flat = np.tile(np.array([[100, 200], [300, 400]], np.uint16), (4, 5))
        s = acquire.s0_box(flat)
        self.assertEqual(s.shape, flat.shape)
        self.assertTrue(np.all(s == 1000))
        codes = rng.integers(0, 4096, (6, 8)).astype(np.uint16)
        self.assertEqual(acquire.s0_box(codes)[2, 3], int(codes[2:4, 3:5].sum()))

    def test_saturation(self):
        codes = np.zeros((10, 10), np.uint16)
        codes[0, :5] = 4095
        codes[1, 0] = 4074  # 0.995 * 4095 = 4074.5: not saturated
        self.assertAlmostEqual(acquire.saturated_fraction(codes, 12), 0.05)

    def test_natural_images(self):
        imgs, origin = acquire.natural_images(3, (96, 64), None, 4)
        self.assertEqual(len(imgs), 3)
        for img in imgs:
            self.assertEqual((img.shape, img.dtype), ((64, 96), np.uint8))
            self.assertGreater(img.std(), 5, "an image, not a flat field")
        again, _ = acquire.natural_images(3, (96, 64), None, 4)
        for a, b in zip(imgs, again):
            np.testing.assert_array_equal(a, b)
        with tempfile.TemporaryDirectory() as d:
            with self.assertRaisesRegex(acquire.AcquireError, r"--images .*: no image files"):
                acquire.natural_images(1, (96, 64), d, 0)
            cv2.imwrite(os.path.join(d, "a.png"), (np.indices((30, 50)).sum(0) * 3).astype(np.uint8))
            imgs, origin = acquire.natural_images(2, (96, 64), d, 0)
            self.assertIn("1 files", origin)
            self.assertEqual(imgs[0].shape, (64, 96))
        for package, d in acquire.RESERVED_IMAGE_DIRS:
            if os.path.isdir(d):
                with self.assertRaisesRegex(acquire.AcquireError, package):
                    acquire.natural_images(1, (96, 64), d, 0)

    def test_polarctl_not_found(self):
        with self.assertRaisesRegex(polard_control.PolarctlError, r"--polarctl /nonexistent: not an executable"):
            polard_control.find_polarctl("/nonexistent")
        with self.assertRaisesRegex(polard_control.PolarctlError, "exactly one of --endpoint URL and --serial S"):
            polard_control.Polard(polarctl=sys.executable)

    def test_mosaic_cell(self):
        self.assertEqual(polard_control.mosaic_cell({"mosaic_phase": {"top_left": "FILTER_ANGLE_90"}}), "90-45/135-0")
        from training.recorded import parse_phase
        for top, cell in polard_control.MOSAIC_CELLS.items():
            dx, dy = parse_phase(cell)
            from training.synthetic import SENSOR_CELL
            self.assertEqual("FILTER_ANGLE_%d" % SENSOR_CELL[(dx, dy)], top)
        with self.assertRaisesRegex(polard_control.PolarctlError, "FILTER_ANGLE_UNSPECIFIED"):
            polard_control.mosaic_cell({})


class StubPolard:
    """polard_control.Polard's snapshot() over a list of frame ids (the capture loop's test)."""

    def __init__(self, frame_ids):
        self.ids = list(frame_ids)
        self.taken = []

    def snapshot(self, directory):
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        fid = self.ids.pop(0) if self.ids else self.taken[-1]
        self.taken.append(fid)
        cv2.imwrite(str(directory / "raw.png"), np.full((4, 6), fid % 4096, np.uint16))
        meta = {"frame_id": str(fid), "pixel_bits": 12, "mosaic_phase": {"top_left": "FILTER_ANGLE_90"}}
        (directory / "metadata.json").write_text(json.dumps(meta))
        return meta


class CaptureLoopTest(unittest.TestCase):
    def capture(self, ids, ack, frames=2):
        acq = acquire.Acquisition.__new__(acquire.Acquisition)
        acq.args = type("Args", (), {"frames_per_image": frames})()
        acq.polard = StubPolard(ids)
        with tempfile.TemporaryDirectory() as d:
            acq.dir = Path(d)
            out = acq.capture(3, "image", ack)
            codes = [int(c[0, 0]) for c, _ in out]
            on_disk = [json.loads((sess.capture_dir(d, 3, "image", k) / "metadata.json").read_text())["frame_id"]
                       for k in range(frames)]
        return [int(m["frame_id"]) for _, m in out], codes, on_disk, acq.polard.taken

    def test_snapshots_again_until_the_acknowledged_frame(self):
        # before the acknowledged 65534 (also across the wrap), then a repeat of a frame taken
        got, codes, on_disk, taken = self.capture([65000, 65533, 65534, 65534, 2, 3], 65534)
        self.assertEqual(got, [65534, 2])
        self.assertEqual(on_disk, ["65534", "2"])   # the kept snapshot is the one in KK/
        self.assertEqual(codes, [65534 % 4096, 2])
        self.assertEqual(taken, [65000, 65533, 65534, 65534, 2])
        got, _, _, taken = self.capture([7, 8, 9], None)   # a real window acknowledges nothing
        self.assertEqual((got, taken), ([7, 8], [7, 8]))

    def test_gives_up_with_a_reason(self):
        with self.assertRaisesRegex(acquire.AcquireError, r"pose 3 image: 200 snapshots, none of a frame at or after "
                                    r"the acknowledged frame 500 \(last frame_id 100\)"):
            self.capture([100] * 300, 500, frames=1)


def free_display_number():
    for n in range(90, 200):
        if not os.path.exists("/tmp/.X%d-lock" % n) and not os.path.exists("/tmp/.X11-unix/X%d" % n):
            return n
    return None


class Xvfb:
    """An Xvfb server on a free display number, its framebuffer in an XWD file."""

    def __init__(self, width=1024, height=768):
        self.fbdir = tempfile.TemporaryDirectory(prefix="lcd-xvfb-")
        self.proc = None
        for _ in range(5):
            n = free_display_number()
            if n is None:
                raise RuntimeError("no free X display number in :90..:199")
            self.proc = subprocess.Popen(["Xvfb", ":%d" % n, "-screen", "0", "%dx%dx24" % (width, height),
                                          "-fbdir", self.fbdir.name, "-nolisten", "tcp", "-noreset", "-nocursor"],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and self.proc.poll() is None:
                if os.path.exists("/tmp/.X11-unix/X%d" % n):
                    self.display = ":%d" % n
                    return
                time.sleep(0.05)
            self.close()
        raise RuntimeError("Xvfb did not start")

    def framebuffer(self):
        """The screen as uint8 [h, w, 3] (B, G, R) from Xvfb's XWD file."""
        raw = Path(self.fbdir.name, "Xvfb_screen0").read_bytes()
        f = struct.unpack(">25I", raw[:100])
        header, width, height, bpp, bpl, ncolors = f[0], f[4], f[5], f[11], f[12], f[19]
        assert bpp == 32, bpp
        start = header + 12 * ncolors
        px = np.frombuffer(raw, np.uint8, count=bpl * height, offset=start).reshape(height, bpl)
        return px[:, :4 * width].reshape(height, width, 4)[:, :, :3]

    def close(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None

    def cleanup(self):
        self.close()
        self.fbdir.cleanup()


WINDOW_SCRIPT = r"""
import json, sys, cv2, numpy as np
sys.path.insert(0, sys.argv[1])
from training.lcd import displays
from training.lcd.board import board_for_screen, render_board
geometry = displays.parse_geometry(sys.argv[2]) if sys.argv[2] else None
d = displays.WindowDisplay(0, geometry, settle_seconds=0.5)
img = render_board(board_for_screen(*d.size))
d.show(img, "board")
out = {"size": d.size, "describe": d.describe, "visible": d.visible(),
       "fullscreen": cv2.getWindowProperty(d.NAME, cv2.WND_PROP_FULLSCREEN),
       "rect": list(cv2.getWindowImageRect(d.NAME)), "monitors": displays.x11_monitors()}
if len(sys.argv) > 3:
    cv2.imwrite(sys.argv[3], img)
print("RESULT " + json.dumps(out), flush=True)
sys.stdin.readline()  # the window stays until the test has read the screen
d.close()
"""


class WindowDisplayTest(unittest.TestCase):
    def test_no_display_is_a_clear_error(self):
        env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
        r = subprocess.run([PYTHON, "-c", "import sys; sys.path.insert(0, %r)\n"
                            "from training.lcd import displays\n"
                            "try:\n displays.WindowDisplay(0)\n"
                            "except displays.DisplayError as e:\n print('ERR', e)\n" % str(REPO)],
                           capture_output=True, text=True, env=env, timeout=60)
        self.assertIn("ERR no display: neither $DISPLAY nor $WAYLAND_DISPLAY is set", r.stdout, r.stderr)
        self.assertIn("--simulate-screen", r.stdout)

    def test_geometry_parsing(self):
        self.assertEqual(displays.parse_geometry("1920x1080+1920+0"), (1920, 0, 1920, 1080))
        with self.assertRaisesRegex(displays.DisplayError, r"--window-geometry '1920x1080': accepted WxH\+X\+Y"):
            displays.parse_geometry("1920x1080")

    @unittest.skipUnless(shutil.which("Xvfb"), "Xvfb is not installed (Debian: xvfb); no display to open a window on")
    def test_full_screen_window_under_xvfb(self):
        x = Xvfb(800, 600)
        try:
            env = dict(os.environ, DISPLAY=x.display, QT_QPA_PLATFORM="xcb")
            env.pop("WAYLAND_DISPLAY", None)
            with tempfile.TemporaryDirectory() as d:
                shown = os.path.join(d, "shown.png")
                p = subprocess.Popen([PYTHON, "-c", WINDOW_SCRIPT, str(REPO), "", shown], stdin=subprocess.PIPE, env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                try:
                    lines = []
                    for line in p.stdout:
                        lines.append(line)
                        if line.startswith("RESULT "):
                            break
                    self.assertTrue(lines and lines[-1].startswith("RESULT "), "".join(lines))
                    out = json.loads(lines[-1][len("RESULT "):])
                    img = cv2.imread(shown, cv2.IMREAD_GRAYSCALE)
                    fb = x.framebuffer().astype(np.int32)
                    p.stdin.write("\n")
                    p.stdin.flush()
                    p.wait(30)
                finally:
                    if p.poll() is None:
                        p.kill()
                        p.wait()
            self.assertEqual(out["monitors"][0][1:5], [0, 0, 800, 600])
            self.assertEqual(out["size"], [800, 600])
            self.assertTrue(out["visible"])
            self.assertEqual(out["fullscreen"], cv2.WINDOW_FULLSCREEN)
            self.assertEqual(out["rect"], [0, 0, 800, 600])
            # the screen shows the board pixel for pixel (grey: B = G = R)
            self.assertEqual(fb.shape, (600, 800, 3))
            np.testing.assert_array_equal(fb[:, :, 0], img)
            np.testing.assert_array_equal(fb[:, :, 1], img)
        finally:
            x.cleanup()

    @unittest.skipUnless(shutil.which("Xvfb"), "Xvfb is not installed (Debian: xvfb); no display to open a window on")
    def test_geometry_and_bad_monitor(self):
        x = Xvfb(800, 600)
        try:
            env = dict(os.environ, DISPLAY=x.display, QT_QPA_PLATFORM="xcb")
            r = subprocess.run([PYTHON, "-c", WINDOW_SCRIPT, str(REPO), "320x200+100+50"], input="\n",
                               capture_output=True, text=True, env=env, timeout=60)
            m = re.search(r"^RESULT (.*)$", r.stdout, re.M)
            self.assertIsNotNone(m, r.stdout + r.stderr)
            out = json.loads(m.group(1))
            self.assertEqual(out["size"], [320, 200])
            self.assertEqual(out["describe"], "window:320x200+100+50")
            r = subprocess.run([PYTHON, "-c", "import sys; sys.path.insert(0, %r)\n"
                                "from training.lcd import displays\n"
                                "try:\n displays.WindowDisplay(3)\n"
                                "except displays.DisplayError as e:\n print('ERR', e)\n" % str(REPO)],
                               capture_output=True, text=True, env=env, timeout=60)
            self.assertRegex(r.stdout, r"ERR --monitor 3: accepted 0\.\.0 \(0: \S+ 800x600\+0\+0\)", r.stderr)
        finally:
            x.cleanup()


def next_frame_id(frame_id, step):
    """GigE Vision frame ids run 1..65535 and skip 0 when they wrap."""
    return (int(frame_id) - 1 + step) % 65535 + 1


class Terminal:
    """A child on a pseudo-terminal (stdin and stdout), for the interactive prompts."""

    def __init__(self, argv, env, cwd):
        import pty
        self.master, slave = pty.openpty()
        self.proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, env=env, cwd=cwd,
                                     close_fds=True)
        os.close(slave)
        self.text = ""

    def expect(self, needle, timeout=60):
        import select
        deadline = time.monotonic() + timeout
        while needle not in self.text:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError("no %r in %ds; the terminal showed:\n%s" % (needle, timeout, self.text))
            r, _, _ = select.select([self.master], [], [], min(left, 0.5))
            if r:
                try:
                    chunk = os.read(self.master, 4096)
                except OSError:
                    chunk = b""
                if not chunk and self.proc.poll() is not None:
                    raise AssertionError("exited (%s) before %r:\n%s" % (self.proc.returncode, needle, self.text))
                self.text += chunk.decode(errors="replace")
        at = self.text.index(needle) + len(needle)
        seen, self.text = self.text[:at], self.text[at:]
        return seen

    def send(self, line):
        os.write(self.master, (line + "\n").encode())

    def close(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        os.close(self.master)


class AcquireIntegrationTest(unittest.TestCase):
    """lcd-acquire against a real polard and polar-fake-camera."""

    @classmethod
    def setUpClass(cls):
        missing = [str(b) for b in (FAKE_CAMERA, POLARD, POLARCTL) if not b.is_file()]
        if missing:
            raise unittest.SkipTest("not built (POLAR_BUILD_DIR=%s): %s" % (BUILD, ", ".join(missing)))
        from bench_child import start_fake_camera
        cls.netns = private_network()
        cls.tmp = tempfile.TemporaryDirectory(prefix="lcd-acquire-test-")
        cls.root = Path(cls.tmp.name)
        cls.screen_dir = cls.root / "screen"
        cls.screen_dir.mkdir()
        # POLAR_LCD_TEST_EMULATE_SCREEN=1: the camera side played here even where the camera has the scene
        cls.lcd = fake_camera_has_lcd() and os.environ.get("POLAR_LCD_TEST_EMULATE_SCREEN") != "1"
        cls.serial = "LA%d" % (os.getpid() % 100000)
        cls.processes = []
        try:
            argv = [str(FAKE_CAMERA), "--serial", cls.serial, "--fps", "20", "--width", "640", "--height", "512",
                    "--pixel-format", "Mono12p", "--render-threads", "2"]
            if cls.lcd:
                argv += ["--scene", "lcd", "--lcd-screen", str(cls.screen_dir), "--lcd-alpha-deg", "30"]
            cam, why = start_fake_camera(argv)
            if not cam:
                raise RuntimeError(why)
            cls.processes.append(cam)
            cls.daemon, cls.endpoint = start_polard(cls.root, cls.serial, cls.processes)
            cls.polard = polard_control.Polard(endpoint=cls.endpoint, polarctl=str(POLARCTL))
        except Exception:
            cls.tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        for p in reversed(getattr(cls, "processes", [])):
            p.close()
        if hasattr(cls, "tmp"):
            cls.tmp.cleanup()

    def acquire(self, session, *extra, env=None):
        argv = [PYTHON, "-m", "training", "lcd-acquire", str(session), "--endpoint", self.endpoint,
                "--polarctl", str(POLARCTL), "--no-prompt"] + list(extra)
        return subprocess.run(argv, cwd=str(REPO), capture_output=True, text=True, timeout=240,
                              env=dict(env or os.environ, POLAR_BUILD_DIR=str(BUILD)))

    def test_1_polard_client(self):
        st = self.polard.status()
        self.assertEqual(st["state"], "CAMERA_STATE_STREAMING")
        self.assertEqual(st["camera"]["serial"], self.serial)
        v = self.polard.get_values("Width", "Height", "PixelFormat")
        self.assertEqual(v, {"Width": 640, "Height": 512, "PixelFormat": "Mono12p"})
        self.assertEqual(self.polard.set("ExposureTime", 8000), 8000.0)
        lock = self.polard.lock_exposure()
        self.assertEqual((lock["exposure_us"], lock["gain_db"]), (8000.0, 0.0))
        if not self.polard.has_feature("ExposureAuto"):  # polard's feature list has no auto features today
            self.assertEqual(lock["auto"]["ExposureAuto"], "absent")
            self.assertTrue(any("ExposureAuto: polard does not offer it" in n for n in lock["notes"]), lock["notes"])
        with tempfile.TemporaryDirectory() as d:
            meta = self.polard.snapshot(Path(d) / "snap")
            self.assertEqual(sorted(p.name for p in (Path(d) / "snap").iterdir()), ["metadata.json", "raw.png"])
            codes, meta2 = sess.read_capture(Path(d) / "snap")
            self.assertEqual(codes.shape, (512, 640))
            self.assertEqual(meta["frame_id"], meta2["frame_id"])
            self.assertEqual(meta["pixel_bits"], 12)
            self.assertLessEqual(int(codes.max()), 4095)
        with self.assertRaisesRegex(polard_control.PolarctlError,
                                    r"`polarctl set ExposureTime -5 --type float`|INVALID_VALUE: ExposureTime"):
            self.polard.set("ExposureTime", -5, "float")
        with self.assertRaisesRegex(polard_control.PolarctlError, r"UNKNOWN_FEATURE.*accepted: ExposureTime"):
            self.polard.get("NoSuchFeature")
        dead = polard_control.Polard(endpoint="tcp://127.0.0.1:1", polarctl=str(POLARCTL), timeout_ms=500)
        with self.assertRaisesRegex(polard_control.PolarctlError, r"failed with exit status 1: .*nothing listens"):
            dead.status()

    def test_2_simulated_session(self):
        session = self.root / "sim-session"
        reader = None
        acks = {}
        if not self.lcd:
            # the camera's side played here: each screen version is "shown" 30 frames (1.5 s) after
            # the next one, so lcd-acquire must take snapshots again until it gets there
            def frame_for(version):
                with tempfile.TemporaryDirectory() as d:
                    f = next_frame_id(self.polard.snapshot(Path(d) / "s")["frame_id"], 30)
                acks[version] = f
                return f
            reader = ScreenReader(self.screen_dir, frame_for, delay_s=0)
        try:
            settings = '{"alpha_deg": 30, "gamma": 2.2}'
            r = self.acquire(session, "--poses", "3", "--simulate-screen", str(self.screen_dir), "--sim-seed", "4",
                             "--sim-settings", settings, "--frames-per-image", "2")
        finally:
            if reader:
                reader.close()
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        if reader:
            self.assertEqual(reader.errors, [])
        s = sess.load(session)
        self.assertEqual((s.screen_width, s.screen_height), acquire.DEFAULT_SIM_SCREEN)
        self.assertEqual(s.display, "fake-camera:%s" % self.screen_dir)
        self.assertEqual(s.frames_per_image, 2)
        self.assertEqual(s.simulation["alpha_deg"], 30.0)
        self.assertEqual(s.simulation["gamma"], 2.2)
        cam = s.camera
        self.assertEqual((cam["serial"], cam["width"], cam["height"], cam["pixel_bits"], cam["phase"]),
                         (self.serial, 640, 512, 12, "90-45/135-0"))
        plan = poses.plan_poses(3, acquire.DEFAULT_SIM_SCREEN, (0, 0, 640, 512), 4)
        self.assertEqual([p.index for p in s.poses], [0, 1, 2])
        board = cv2.imread(str(session / "shown/board.png"), cv2.IMREAD_UNCHANGED)
        self.assertEqual(board.shape, (600, 960))
        self.assertFalse(cv2.imread(str(session / "shown/black.png"), cv2.IMREAD_UNCHANGED).any())
        for p, planned in zip(s.poses, plan):
            np.testing.assert_allclose(np.array(p.simulated_homography).reshape(3, 3), planned.homography)
            self.assertEqual(cv2.imread(str(session / p.image), cv2.IMREAD_UNCHANGED).shape, (600, 960))
            log = json.loads((session / p.dir_name / "captures.json").read_text())
            for kind in sess.KINDS:
                ids = log[kind]["frame_ids"]
                ack = log[kind]["acknowledged_frame_id"]
                self.assertEqual(len(set(ids)), 2, "two different frames per shown image")
                for f in ids:
                    self.assertTrue(polard_control.frame_at_or_after(f, ack), (kind, f, ack))
                for k in range(2):
                    codes, meta = sess.read_capture(sess.capture_dir(session, p.index, kind, k))
                    self.assertEqual(codes.shape, (512, 640))
                    self.assertEqual(int(meta["frame_id"]), ids[k])
            if self.lcd:
                self.assertTrue(p.board_detected, p.problems)
                self.assertEqual(p.problems, [])
                self.assertGreaterEqual(p.board_corners, 12)
                self.assertIn("pose %d/3: board %d corners" % (p.index + 1, p.board_corners), r.stdout)
                # the board as detected where the pose plan put the screen (screen corners within 1 px)
                from training.lcd.board import BoardSpec, detect_board
                codes, _ = sess.read_capture(sess.capture_dir(session, p.index, "board", 0))
                det = detect_board(acquire.s0_box(codes), BoardSpec.from_dict(s.board))
                corners = poses.screen_corners(acquire.DEFAULT_SIM_SCREEN)
                np.testing.assert_allclose(poses.project(det.homography, corners), planned.corners(
                    acquire.DEFAULT_SIM_SCREEN), atol=1.5)
            else:
                self.assertFalse(p.board_detected)
                self.assertIn("board not detected", p.problems)
                self.assertIn("pose %d/3: board not detected" % (p.index + 1), r.stdout)
        if reader:
            # what the screen showed: the board, the pose's image, black, at the pose's homography
            self.assertEqual(len(reader.states), 9)
            for k, st in enumerate(reader.states):
                p = s.poses[k // 3]
                np.testing.assert_allclose(st["homography"], np.array(p.simulated_homography).reshape(3, 3))
                expect = [board, cv2.imread(str(session / p.image), cv2.IMREAD_UNCHANGED), np.zeros_like(board)][k % 3]
                np.testing.assert_array_equal(st["image"], expect)
                self.assertEqual(log_ack(session, p, k % 3), acks[st["version"]])
        self.assertIn("session %s: 3 pose(s), %d accepted" % (session, 3 if self.lcd else 0), r.stdout)
        # a second run into the same session is refused
        again = self.acquire(session, "--poses", "1", "--simulate-screen", str(self.screen_dir))
        self.assertEqual(again.returncode, 1)
        self.assertIn("already holds a session", again.stderr)

    def test_3_errors_name_the_option(self):
        r = self.acquire(self.root / "x1", "--poses", "0", "--simulate-screen", str(self.screen_dir))
        self.assertEqual(r.returncode, 2)
        self.assertIn("--poses: '0': accepted a pose count in 1..1000", r.stderr)
        r = self.acquire(self.root / "x2", "--simulate-screen", str(self.screen_dir), "--sim-settings", '{"gama": 2}')
        self.assertEqual(r.returncode, 1)
        self.assertIn("--sim-settings: unknown key 'gama'", r.stderr)
        env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
        r = self.acquire(self.root / "x3", "--poses", "1", env=env)
        self.assertEqual(r.returncode, 1)
        self.assertIn("lcd-acquire: no display: neither $DISPLAY nor $WAYLAND_DISPLAY is set", r.stderr)
        r = self.acquire(self.root / "x4", "--simulate-screen", str(self.root / "nowhere"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("--simulate-screen %s: not a directory" % (self.root / "nowhere"), r.stderr)

    @unittest.skipUnless(shutil.which("Xvfb"), "Xvfb is not installed (Debian: xvfb); no display to open a window on")
    def test_4_real_window_session(self):
        """The command with a real full-screen window (under Xvfb), capturing through polard. The
        fake camera does not see this screen, so the live check must report the board missing."""
        x = Xvfb(800, 600)
        try:
            env = dict(os.environ, DISPLAY=x.display, QT_QPA_PLATFORM="xcb")
            env.pop("WAYLAND_DISPLAY", None)
            session = self.root / "window-session"
            r = self.acquire(session, "--poses", "2", "--settle", "0.2", env=env)
        finally:
            x.cleanup()
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        s = sess.load(session)
        self.assertRegex(s.display, r"^window:0:\S+:800x600\+0\+0$")
        self.assertEqual((s.screen_width, s.screen_height), (800, 600))
        self.assertEqual(s.settle_seconds, 0.2)
        self.assertIsNone(s.simulation)
        self.assertEqual(len(s.poses), 2)
        for p in s.poses:
            self.assertIsNone(p.simulated_homography)
            self.assertFalse(p.accepted)
            self.assertIn("board not detected", p.problems)
            for kind in sess.KINDS:
                self.assertTrue((sess.capture_dir(session, p.index, kind, 0) / "raw.png").is_file())


    @unittest.skipUnless(shutil.which("Xvfb"), "Xvfb is not installed (Debian: xvfb); no display to open a window on")
    def test_5_prompts(self):
        """The prompts of a real-window session from a terminal: Enter for each pose, the live
        check's retry offer (the fake camera does not see the window, so the board is never
        found), 'k' to keep a pose with its problems, 'q' to stop with the finished poses kept."""
        x = Xvfb(640, 480)
        session = self.root / "interactive"
        try:
            env = dict(os.environ, DISPLAY=x.display, QT_QPA_PLATFORM="xcb", POLAR_BUILD_DIR=str(BUILD))
            env.pop("WAYLAND_DISPLAY", None)
            t = Terminal([PYTHON, "-m", "training", "lcd-acquire", str(session), "--endpoint", self.endpoint,
                          "--polarctl", str(POLARCTL), "--poses", "3", "--settle", "0.1"], env, str(REPO))
            try:
                t.expect("pose 1/3: rotate the camera or the screen")
                t.expect("press Enter (q to stop)")
                t.send("")
                t.expect("pose 1/3: board not detected, 0.0% saturated")
                t.expect("'k' keeps the pose with its problems, 'q' stops:")
                t.send("")                      # retry: shown and captured again
                t.expect("pose 1/3: board not detected")
                t.expect("'q' stops:")
                t.send("k")
                t.expect("pose 2/3: rotate the camera or the screen")
                t.send("q")
                t.expect("stopped: 1 pose(s) kept in %s" % session)
                out = t.expect("session %s: 1 pose(s), 0 accepted" % session)
                t.proc.wait(30)
                self.assertEqual(t.proc.returncode, 0, out)
            finally:
                t.close()
        finally:
            x.cleanup()
        s = sess.load(session)
        self.assertEqual([p.index for p in s.poses], [0])
        self.assertEqual(s.poses[0].problems, ["board not detected"])
        self.assertTrue((sess.capture_dir(session, 0, "black", 0) / "raw.png").is_file())
        self.assertFalse((session / "pose-001").exists())


    def test_6_interrupted_session_keeps_its_poses(self):
        import signal
        session = self.root / "interrupted"
        argv = [PYTHON, "-m", "training", "lcd-acquire", str(session), "--endpoint", self.endpoint, "--polarctl",
                str(POLARCTL), "--no-prompt", "--poses", "40", "--simulate-screen", str(self.screen_dir)]
        p = subprocess.Popen(argv, cwd=str(REPO), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             env=dict(os.environ, POLAR_BUILD_DIR=str(BUILD)))
        reader = None
        if not self.lcd:
            reader = ScreenReader(self.screen_dir, lambda v: next_frame_id(
                self.polard.snapshot(self.root / "interrupt-ack")["frame_id"], 1), delay_s=0)
        try:
            lines = []
            for line in p.stdout:
                lines.append(line)
                if line.startswith("pose 2/40: board"):
                    break
            self.assertTrue(lines and lines[-1].startswith("pose 2/40"), "".join(lines))
            p.send_signal(signal.SIGINT)
            rest, _ = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
            if reader:
                reader.close()
        self.assertEqual(p.returncode, 130, "".join(lines) + rest)
        m = re.search(r"interrupted: (\d+) pose\(s\) kept in", rest)
        self.assertIsNotNone(m, rest)
        s = sess.load(session)
        self.assertEqual(len(s.poses), int(m.group(1)))
        self.assertGreaterEqual(len(s.poses), 1)
        self.assertLess(len(s.poses), 40)
        for pose in s.poses:
            for kind in sess.KINDS:
                self.assertTrue((sess.capture_dir(session, pose.index, kind, 0) / "raw.png").is_file())

def log_ack(session, pose, kind_index):
    log = json.loads((Path(session) / pose.dir_name / "captures.json").read_text())
    return log[sess.KINDS[kind_index]]["acknowledged_frame_id"]
