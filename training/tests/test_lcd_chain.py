"""The LCD chain of issue 21 end to end: lcd-acquire shows 12 simulated screen poses (in-plane
rotation over 0-180 deg, tilt up to 20 deg) to polar-fake-camera --scene lcd through polard,
with the sensor's polariser axes off by a few tenths of a degree to a degree and shot/read noise;
then lcd-truth makes the ground truth from that session alone; then the truth is checked against
polar-synth's exact truth of the same screen states (polar-synth --scene lcd --lcd-screen DIR with
the same settings, the pose's homography and shown images):

  - alpha within 0.2 deg of the simulated value;
  - inside lcd-truth's masks: the AoLP within 0.5 deg MAE of the image frame's truth AoLP per
    pose; S0 within 1% (mean |error| / mean, over all the session's masked pixels; every pose
    within 2%) of S0(image) - S0(black) (the black capture is subtracted: the ambient light and
    the screen's black level cancel), times the camera's exposure scale (ExposureTime / 10 ms *
    10^(Gain / 20)); the found homography within 0.5 px of the simulated one over the screen;
  - every pose's board found by the live check and used by lcd-truth.

The polariser offsets have zero mean: a common offset of all four filters is a rotation of the
sensor, indistinguishable from a rotation of the screen's polarisation, so it would (rightly)
move the fitted alpha. Skips, with the reason, when a binary or module is missing.

Run: POLAR_BUILD_DIR=build /usr/bin/python3 training/tests/run_module.py lcd_chain"""
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO / "bench"))
from test_lcd_acquire import (BUILD, FAKE_CAMERA, POLARCTL, POLARD, PYTHON, fake_camera_has_lcd,  # noqa: E402
                              private_network, start_polard)
from training.lcd import session as sess  # noqa: E402

POLAR_SYNTH = BUILD / "scene/polar-synth"
POSES = 12
SIM_SEED = 21
PHYSICS = {"alpha_deg": 30.0, "gamma": 2.2, "black": 0.02, "gain": 0.8, "ambient": 0.05}
# degrees added to the 0/45/90/135 filters' axes, mean 0 (POLAR_LCD_CHAIN_OFFSETS=a,b,c,d for others)
OFFSETS = [float(v) for v in os.environ.get("POLAR_LCD_CHAIN_OFFSETS", "0.6,-0.4,-0.8,0.6").split(",")]
CAMERA_SEED = 5


def synth_has_lcd():
    if not POLAR_SYNTH.is_file():
        return False
    r = subprocess.run([str(POLAR_SYNTH), "--help"], capture_output=True, text=True, timeout=20)
    return "--lcd-screen" in r.stdout + r.stderr


def missing():
    for b in (FAKE_CAMERA, POLARD, POLARCTL, POLAR_SYNTH):
        if not b.is_file():
            return "%s is not built (POLAR_BUILD_DIR=%s)" % (b, BUILD)
    if not fake_camera_has_lcd():
        return "%s has no --scene lcd / --lcd-screen (rebuild polar-fake-camera)" % FAKE_CAMERA
    if not synth_has_lcd():
        return "%s has no --scene lcd / --lcd-screen (rebuild polar-synth)" % POLAR_SYNTH
    for module in ("training.lcd.acquire", "training.lcd.ground_truth"):
        if importlib.util.find_spec(module) is None:
            return "Python module %s is missing" % module
    return None


def aolp_error_deg(a, b):
    d = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64)) % np.pi
    return np.degrees(np.minimum(d, np.pi - d))


def lcd_flags(physics):
    return ["--lcd-alpha-deg", repr(physics["alpha_deg"]), "--lcd-gamma", repr(physics["gamma"]),
            "--lcd-black", repr(physics["black"]), "--lcd-gain", repr(physics["gain"]),
            "--lcd-ambient", repr(physics["ambient"])]


class LcdChainTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        why = missing()
        if why:
            raise unittest.SkipTest(why)
        from bench_child import start_fake_camera
        private_network()
        cls.tmp = tempfile.TemporaryDirectory(prefix="lcd-chain-")
        cls.root = Path(cls.tmp.name)
        cls.screen_dir = cls.root / "screen"
        cls.screen_dir.mkdir()
        cls.serial = "LC%d" % (os.getpid() % 100000)
        cls.processes = []
        try:
            argv = [str(FAKE_CAMERA), "--serial", cls.serial, "--fps", "20", "--width", "640", "--height", "512",
                    "--pixel-format", "Mono12p", "--render-threads", "4", "--scene", "lcd",
                    "--lcd-screen", str(cls.screen_dir), "--noise", "--seed", str(CAMERA_SEED),
                    "--polariser-offsets-deg", ",".join(repr(v) for v in OFFSETS)] + lcd_flags(PHYSICS)
            cam, why = start_fake_camera(argv)
            if not cam:
                raise RuntimeError(why)
            cls.processes.append(cam)
            _, endpoint = start_polard(cls.root, cls.serial, cls.processes)
            cls.session = cls.root / "session"
            settings = dict(PHYSICS, polariser_offsets_deg=OFFSETS, noise=True, seed=CAMERA_SEED)
            t0 = time.monotonic()
            env = dict(os.environ, POLAR_BUILD_DIR=str(BUILD))
            r = subprocess.run([PYTHON, "-m", "training", "lcd-acquire", str(cls.session), "--endpoint", endpoint,
                                "--polarctl", str(POLARCTL), "--no-prompt", "--poses", str(POSES),
                                "--simulate-screen", str(cls.screen_dir), "--sim-seed", str(SIM_SEED),
                                "--sim-settings", json.dumps(settings)],
                               cwd=str(REPO), capture_output=True, text=True, timeout=300, env=env)
            cls.acquire_output = r.stdout + r.stderr
            cls.acquire_s = time.monotonic() - t0
            if r.returncode != 0:
                raise RuntimeError("lcd-acquire failed (%d):\n%s" % (r.returncode, cls.acquire_output))
        except Exception:
            cls.tearDownClass()
            raise
        finally:
            for p in reversed(cls.processes):
                p.close()
            cls.processes = []
        t0 = time.monotonic()
        cls.pairs = cls.root / "pairs"
        r = subprocess.run([PYTHON, "-m", "training", "lcd-truth", str(cls.session), "-o", str(cls.pairs),
                            "--no-pictures"], cwd=str(REPO), capture_output=True, text=True, timeout=300, env=env)
        cls.truth_output = r.stdout + r.stderr
        cls.truth_s = time.monotonic() - t0
        if r.returncode != 0:
            cls.tearDownClass()
            raise RuntimeError("lcd-truth failed (%d):\n%s" % (r.returncode, cls.truth_output))
        cls.report = json.loads((cls.pairs / "report.json").read_text())
        cls.s = sess.load(cls.session)

    @classmethod
    def tearDownClass(cls):
        for p in reversed(getattr(cls, "processes", [])):
            p.close()
        if hasattr(cls, "tmp"):
            cls.tmp.cleanup()

    def synth_truth(self, pose, image_path, name):
        """polar-synth's truth (S0, AoLP) of the screen showing `image_path` at the pose's homography."""
        d = self.root / "synth" / ("%s-%03d" % (name, pose.index))
        screen = d / "screen"
        screen.mkdir(parents=True, exist_ok=True)
        img = cv2.imread(str(image_path), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(screen / "shown.png"), img)
        (screen / "screen.txt").write_text("polard-lcd-screen 1\nversion 1\nimage shown.png\nhomography %s\n"
                                           % " ".join("%.17g" % v for v in pose.simulated_homography))
        out = d / "out"
        r = subprocess.run([str(POLAR_SYNTH), "--scene", "lcd", "--lcd-screen", str(screen), "--output-dir", str(out),
                            "--width", "640", "--height", "512", "--bits", "16"] + lcd_flags(PHYSICS),
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return (cv2.imread(str(out / "truth_s0.tiff"), cv2.IMREAD_UNCHANGED),
                cv2.imread(str(out / "truth_aolp.tiff"), cv2.IMREAD_UNCHANGED))

    def test_1_acquisition_accepted_every_pose(self):
        self.assertEqual(len(self.s.poses), POSES)
        self.assertEqual(self.s.simulation["polariser_offsets_deg"], OFFSETS)
        for p in self.s.poses:
            self.assertTrue(p.accepted, (p.index, p.problems))
            self.assertGreaterEqual(p.board_corners, 30, p.index)  # of 40
        rolls = sorted(p["roll_deg"] for p in self.s.simulation["poses"])
        tilts = [p["tilt_deg"] for p in self.s.simulation["poses"]]
        self.assertLess(np.diff(rolls + [rolls[0] + 180]).max(), 30.0)
        self.assertAlmostEqual(max(tilts), 20.0)
        print("lcd chain: acquisition of %d poses %.1f s, lcd-truth %.1f s; corners per pose %d..%d"
              % (POSES, self.acquire_s, self.truth_s, min(p.board_corners for p in self.s.poses),
                 max(p.board_corners for p in self.s.poses)))

    def test_2_alpha(self):
        err = abs((self.report["alpha_deg"] - PHYSICS["alpha_deg"] + 90) % 180 - 90)
        print("lcd chain: alpha %.4f deg (simulated %.1f, polariser offsets %s): error %.4f deg, RMS residual "
              "%.3f deg" % (self.report["alpha_deg"], PHYSICS["alpha_deg"], OFFSETS, err,
                            self.report.get("alpha_rms_residual_deg", float("nan"))))
        self.assertLess(err, 0.2)

    def test_3_truth_against_polar_synth(self):
        self.assertEqual(self.report["poses_used"], POSES, self.report.get("poses_not_used"))
        cam = self.s.camera
        scale = cam["exposure_us"] / 10000.0 * 10 ** (cam["gain_db"] / 20.0)
        grid = np.stack(np.meshgrid(np.linspace(0, self.s.screen_width, 9),
                                    np.linspace(0, self.s.screen_height, 7)), -1).reshape(-1, 2)
        maes, s0_errs, covered, abs_sum, truth_sum = [], [], [], 0.0, 0.0
        for p in self.s.poses:
            with self.subTest(pose=p.index):
                split = "held-out" if p.index % 4 == 3 else "train"
                d = self.pairs / split / p.dir_name
                mask = cv2.imread(str(d / "mask.png"), cv2.IMREAD_UNCHANGED) == 255
                aolp = cv2.imread(str(d / "truth_aolp.tiff"), cv2.IMREAD_UNCHANGED)
                s0 = cv2.imread(str(d / "truth_s0.tiff"), cv2.IMREAD_UNCHANGED).astype(np.float64)
                s0_img, aolp_img = self.synth_truth(p, self.session / p.image, "image")
                s0_black, _ = self.synth_truth(p, self.session / "shown/black.png", "black")
                t_s0 = scale * (s0_img.astype(np.float64) - s0_black)
                self.assertGreater(mask.mean(), 0.1)
                mae = float(aolp_error_deg(aolp[mask], aolp_img[mask]).mean())
                err = s0[mask] - t_s0[mask]
                s0_err = float(np.abs(err).mean() / t_s0[mask].mean())
                abs_sum += float(np.abs(err).sum())
                truth_sum += float(t_s0[mask].sum())
                maes.append(mae)
                s0_errs.append(s0_err)
                covered.append(float(mask.mean()))
                h_found = np.array(json.loads((d / "meta.json").read_text())["homography"]).reshape(3, 3)
                h_true = np.array(p.simulated_homography).reshape(3, 3)
                h_err = float(np.linalg.norm(project(h_found, grid) - project(h_true, grid), axis=1).max())
                sim = self.s.simulation["poses"][p.index]
                print("  pose %2d (roll %5.1f, tilt %4.1f): homography %.3f px, AoLP MAE %.4f deg, S0 error %.4f "
                      "(bias %+.4f), mask %.1f%%" % (p.index, sim["roll_deg"], sim["tilt_deg"], h_err, mae, s0_err,
                                                     float(err.mean() / t_s0[mask].mean()), 100 * mask.mean()))
                self.assertLess(h_err, 0.5)
                self.assertLess(mae, 0.5)
                self.assertLess(s0_err, 0.02, "a pose far off")
        session_s0 = abs_sum / truth_sum
        print("lcd chain: truth AoLP MAE per pose max %.4f deg (mean %.4f); S0 mean |err| / mean S0 over the "
              "session %.4f, per pose %.4f..%.4f; mask %.0f-%.0f%% of the sensor"
              % (max(maes), np.mean(maes), session_s0, min(s0_errs), max(s0_errs), 100 * min(covered),
                 100 * max(covered)))
        self.assertLess(session_s0, 0.01)


def project(h, points):
    q = np.c_[points, np.ones(len(points))] @ h.T
    return q[:, :2] / q[:, 2:3]


if __name__ == "__main__":
    unittest.main(verbosity=2)
