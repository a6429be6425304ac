"""lcd-truth (training/lcd/ground_truth.py) on simulated LCD sessions that this test renders itself
with the physics of docs/lcd-calibration.md, independently of training/lcd (and of the C++
simulation, scene/lcd_scene.h):
the shown image sampled bilinearly at each sensor pixel centre's preimage under a known
homography, the screen's response gain * (black + (1 - black) p^gamma), light fully polarised
along alpha pushed through the homography's Jacobian (here by finite differences), unpolarised
ambient everywhere, training/synthetic.py's mosaic (phase 1,0), shot/read noise and 12-bit codes.

13 poses on a 640x512 sensor (in-plane rotation covering 0-180 deg, tilts up to 20 deg, the
screen ~60% of the width); pose 12 shows no board and must be reported, not written. Checked:
alpha within 0.2 deg; the truth AoLP within 0.5 deg MAE and S0 within 1% (mean |err| / mean S0)
of the rendered truth inside the mask; the pairs in the layout training/recorded.py reads; the
paper's plain CDF matching measured for comparison (it is the noise-biased method the default
replaces); hostile session files refused with errors naming the file and field."""
import json
import math
import shutil
import sys
import tempfile
import unittest
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_lcd_board import pose_homography, preimages, sample_screen  # noqa: E402

from training import recorded, sources, synthetic  # noqa: E402
from training.lcd import board as B  # noqa: E402
from training.lcd import ground_truth as GT  # noqa: E402
from training.lcd import session as S  # noqa: E402

SCREEN = (1920, 1080)
SENSOR = (640, 512)
PHASE = (1, 0)
BITS = 12
TOP_LEFT = {(0, 0): "FILTER_ANGLE_90", (1, 0): "FILTER_ANGLE_45", (0, 1): "FILTER_ANGLE_135", (1, 1): "FILTER_ANGLE_0"}
PHYSICS = dict(alpha_deg=30.0, gain=0.8, black=0.02, gamma=2.2, ambient=0.05)
# (roll, tilt, tilt direction) of the 12 good poses: roll over 0-180, tilts 0-20 deg
POSES = [(7.5 + 15 * k, (0, 10, 20, 15)[k % 4], 37 * k) for k in range(12)]
HIDDEN = 12   # the 13th pose shows a black screen instead of the board


def shown_image(seed):
    """A procedural natural-looking screen image (dead leaves, softened, with shading), 8-bit."""
    rng = np.random.default_rng([0x1CD, seed])
    small, _ = sources.dead_leaves(rng, (270, 480), rmin=2.0)
    img = cv2.resize(small, SCREEN, interpolation=cv2.INTER_CUBIC)
    img = cv2.GaussianBlur(img, (0, 0), 2.0)
    img = img + 0.25 * sources.smooth_field(rng, (SCREEN[1], SCREEN[0]), cells=3)
    lo, hi = np.percentile(img, [1, 99])
    img = np.clip((img - lo) / (hi - lo) * 0.9 + 0.05, 0, 1)
    return (img * 255 + 0.5).astype(np.uint8)


def true_aolp(h, u, v, alpha_deg):
    """The projected polarisation direction by central differences of the homography (not its
    analytic Jacobian, which ground_truth uses): d = (P(q + eps e) - P(q - eps e)) / 2 eps."""
    a = math.radians(alpha_deg)
    e = (math.cos(a), -math.sin(a))
    eps = 0.25

    def proj(uu, vv):
        w = h[2, 0] * uu + h[2, 1] * vv + h[2, 2]
        return (h[0, 0] * uu + h[0, 1] * vv + h[0, 2]) / w, (h[1, 0] * uu + h[1, 1] * vv + h[1, 2]) / w

    x1, y1 = proj(u + eps * e[0], v + eps * e[1])
    x0, y0 = proj(u - eps * e[0], v - eps * e[1])
    return synthetic.wrap_aolp(np.arctan2(-(y1 - y0), x1 - x0))


def imperfect_mosaic(s0, aolp, dolp, phase, offsets_deg, crosstalk):
    """The documented sensor imperfections (tests/fake-camera/README.md): per-filter polariser offsets (degrees added to the
    0/45/90/135 axes) and crosstalk c (v -> (1 - c) v + c/4 * its 4 neighbours)."""
    theta = synthetic.filter_angles(s0.shape, phase)
    off = np.zeros_like(theta)
    for a, o in zip((0, 45, 90, 135), offsets_deg):
        off[theta == a] = o
    v = synthetic.intensities(s0, aolp, dolp, theta + off).astype(np.float32)
    n = cv2.filter2D(v, -1, np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.float32), borderType=cv2.BORDER_REFLECT_101)
    return ((1 - crosstalk) * v + crosstalk / 4 * n).astype(np.float32)


def render(h, shown, rng, texture, physics=PHYSICS, frames=1):
    """[frames] uint16 code images of the screen showing `shown` (float [0, 1], screen grid, or
    None: screen off) at homography h, and the noise-free truth (S0 of the screen's light alone,
    AoLP, inside)."""
    u, v = preimages(h, SENSOR)
    inside = (u >= 0) & (u < SCREEN[0]) & (v >= 0) & (v < SCREEN[1])
    p = sample_screen(shown, u, v) if shown is not None else np.zeros(u.shape, np.float32)
    g, b, gamma, amb = physics["gain"], physics["black"], physics["gamma"], physics["ambient"]
    screen = np.where(inside, g * (b + (1 - b) * p.astype(np.float64) ** gamma), 0.0)
    s0 = np.where(inside, screen + amb, amb * texture)
    dolp = np.where(inside, screen / s0, 0.0)
    aolp = np.where(inside, true_aolp(h, u, v, physics["alpha_deg"]), 0.0)
    s0, aolp, dolp = (x.astype(np.float32) for x in (s0, aolp, dolp))
    if physics.get("offsets_deg") or physics.get("crosstalk"):
        clean = imperfect_mosaic(s0, aolp, dolp, PHASE, physics.get("offsets_deg", (0, 0, 0, 0)),
                                 physics.get("crosstalk", 0.0))
    else:
        clean = synthetic.mosaic_from_stokes(s0, aolp, dolp, PHASE)
    codes = []
    for _ in range(frames):
        m, _, _ = synthetic.add_noise_and_quantise(rng, clean, noise=True, bits=BITS)
        codes.append(np.round(m * ((1 << BITS) - 1)).astype(np.uint16))
    # the truth of image - black: the screen's light above its black level
    truth_s0 = np.where(inside, g * (1 - b) * p.astype(np.float64) ** gamma, 0.0)
    return codes, truth_s0, aolp, inside


def write_capture(d, codes, frame_id):
    d.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(d / "raw.png"), codes)
    meta = {"frame_id": str(frame_id), "width": SENSOR[0], "height": SENSOR[1], "pixel_format": "PolarizeMono12p",
            "pixel_bits": BITS, "mosaic_phase": {"dx": PHASE[0], "top_left": TOP_LEFT[PHASE]}}
    if PHASE[1]:
        meta["mosaic_phase"]["dy"] = PHASE[1]
    (d / "metadata.json").write_text(json.dumps(meta, indent=1))


def make_session(root, poses=POSES, hidden=(HIDDEN,), physics=PHYSICS, frames=1, seed=0):
    """Writes a simulated session under `root`; returns {pose index: (truth S0, truth AoLP, inside, H)}."""
    root = Path(root)
    (root / "shown").mkdir(parents=True, exist_ok=True)
    spec = B.board_for_screen(*SCREEN)
    board_img = B.render_board(spec)
    cv2.imwrite(str(root / "shown" / "board.png"), board_img)
    cv2.imwrite(str(root / "shown" / "black.png"), np.zeros((SCREEN[1], SCREEN[0]), np.uint8))
    board_f = board_img.astype(np.float32) / 255.0
    rng = np.random.default_rng([0x7E57, seed])
    texture = np.clip(0.8 + 0.3 * sources.smooth_field(rng, (SENSOR[1], SENSOR[0]), cells=6), 0.3, 1.5)
    all_poses = list(poses) + [poses[k % len(poses)] for k in hidden]
    truth, pose_list, frame_id = {}, [], 100
    for k, (roll, tilt, tdir) in enumerate(all_poses):
        h = pose_homography(SCREEN, SENSOR, roll, tilt, tdir, cover=0.6, shift=(8.0 * math.sin(k), 6.0 * math.cos(k)))
        img = shown_image(seed * 100 + k)
        name = "shown/image-%03d.png" % k
        cv2.imwrite(str(root / name), img)
        for kind, shown in (("board", None if k in hidden else board_f), ("image", img.astype(np.float32) / 255.0),
                            ("black", np.zeros_like(board_f))):
            codes, t_s0, t_aolp, inside = render(h, shown, rng, texture, physics, frames)
            for f, c in enumerate(codes):
                write_capture(S.capture_dir(root, k, kind, f), c, frame_id)
                frame_id += 1
            if kind == "image":
                truth[k] = (t_s0, t_aolp, inside, h)
        pose_list.append(S.Pose(index=k, image=name, board_detected=k not in hidden, board_corners=0,
                                simulated_homography=[float(x) for x in h.ravel()]))
    sess = S.Session(screen_width=SCREEN[0], screen_height=SCREEN[1], display="fake-camera:test",
                     board=spec.to_dict(), camera={"serial": "SIM-1", "width": SENSOR[0], "height": SENSOR[1],
                                                   "pixel_bits": BITS, "exposure_us": 10000, "gain_db": 0.0,
                                                   "phase": "45-90/0-135"},
                     frames_per_image=frames, poses=pose_list, simulation=dict(physics), created="test")
    S.save(root, sess)
    return truth


def aolp_error_deg(a, b):
    d = np.abs(np.asarray(a, np.float64) - np.asarray(b, np.float64)) % np.pi
    return np.degrees(np.minimum(d, np.pi - d))


class LcdTruthOnASimulatedSession(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.root = Path(cls.tmp.name)
        cls.session = cls.root / "session"
        cls.truth = make_session(cls.session)
        cls.pairs = cls.root / "pairs"
        cls.report = GT.process(cls.session, cls.pairs, GT.Options())

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def pose_dir(self, k):
        split = "held-out" if k % 4 == 3 else "train"
        return self.pairs / split / ("pose-%03d" % k)

    def test_alpha_is_recovered(self):
        err = abs((self.report["alpha_deg"] - PHYSICS["alpha_deg"] + 90) % 180 - 90)
        print("lcd-truth: alpha %.4f deg (simulated %.1f): error %.4f deg, RMS residual %.3f deg over %d pixels"
              % (self.report["alpha_deg"], PHYSICS["alpha_deg"], err, self.report["alpha_rms_residual_deg"],
                 self.report["alpha_pixels"]))
        self.assertLess(err, 0.2)
        self.assertGreater(self.report["alpha_pixels"], 10000)

    def test_truth_aolp_and_s0_match_the_rendered_truth_inside_the_mask(self):
        maes, s0_errs = [], []
        for k in range(len(POSES)):
            with self.subTest(pose=k):
                d = self.pose_dir(k)
                t_s0, t_aolp, inside, _ = self.truth[k]
                mask = cv2.imread(str(d / "mask.png"), cv2.IMREAD_UNCHANGED) == 255
                self.assertGreater(mask.mean(), 0.15)
                self.assertFalse((mask & ~inside).any(), "mask outside the rendered screen")
                aolp = cv2.imread(str(d / "truth_aolp.tiff"), cv2.IMREAD_UNCHANGED)
                s0 = cv2.imread(str(d / "truth_s0.tiff"), cv2.IMREAD_UNCHANGED)
                mae = float(aolp_error_deg(aolp[mask], t_aolp[mask]).mean())
                s0_err = float(np.abs(s0[mask] - t_s0[mask]).mean() / t_s0[mask].mean())
                maes.append(mae)
                s0_errs.append(s0_err)
                self.assertLess(mae, 0.5)
                self.assertLess(s0_err, 0.01)
                self.assertTrue(np.all(aolp >= -np.pi / 2) and np.all(aolp < np.pi / 2))
        print("lcd-truth: truth AoLP MAE per pose max %.4f deg (mean %.4f); S0 mean |err| / mean S0 max %.4f "
              "(mean %.4f)" % (max(maes), np.mean(maes), max(s0_errs), np.mean(s0_errs)))

    def test_the_hidden_board_pose_is_reported_and_not_written(self):
        self.assertFalse(any((self.pairs / s / ("pose-%03d" % HIDDEN)).exists() for s in GT.SPLITS))
        rep = json.loads((self.pairs / "report.json").read_text())
        not_used = {p["pose"]: p["problems"] for p in rep["poses_not_used"]}
        self.assertEqual(list(not_used), [HIDDEN])
        self.assertIn("board not detected", " ".join(not_used[HIDDEN]))
        self.assertEqual(rep["poses_used"], len(POSES))
        self.assertEqual((rep["poses_train"], rep["poses_held_out"]), (9, 3))

    def test_pairs_are_in_the_recorded_layout_and_split_by_pose(self):
        held = sorted(p.name for p in (self.pairs / "held-out").iterdir())
        train = sorted(p.name for p in (self.pairs / "train").iterdir())
        self.assertEqual(held, ["pose-003", "pose-007", "pose-011"])
        self.assertEqual(len(train), 9)
        for d in [self.pairs / "train" / n for n in train] + [self.pairs / "held-out" / n for n in held]:
            frame = recorded.RecordedFrame(d)
            self.assertEqual((frame.bits, frame.phase), (BITS, PHASE))
            (m, s0, aolp, dolp), mask = frame.load_with_mask()
            self.assertEqual(m.shape, (SENSOR[1], SENSOR[0]))
            self.assertEqual(m.dtype, np.float32)
            self.assertGreaterEqual(float(m.min()), 0.0)
            self.assertTrue(np.array_equal(dolp == 1, mask))
            meta = json.loads((d / "meta.json").read_text())
            self.assertEqual(meta["phase"], "1,0")
        # the mosaic is the black-subtracted capture, normalised by the 12-bit full scale
        k = 0
        img = cv2.imread(str(S.capture_dir(self.session, k, "image", 0) / "raw.png"), cv2.IMREAD_UNCHANGED)
        blk = cv2.imread(str(S.capture_dir(self.session, k, "black", 0) / "raw.png"), cv2.IMREAD_UNCHANGED)
        m = cv2.imread(str(self.pose_dir(k) / "mosaic.tiff"), cv2.IMREAD_UNCHANGED)
        want = np.clip((img.astype(np.float64) - blk) / 4095.0, 0, None)
        self.assertLess(float(np.abs(m - want).max()), 1e-6)

    def test_report_has_per_pose_figures_and_pictures(self):
        rep = self.report
        for p in rep["poses"]:
            if p["index"] == HIDDEN:
                self.assertFalse(p["used"])
                continue
            self.assertTrue(p["used"])
            self.assertGreater(p["corners"], 20)
            self.assertLess(p["reprojection_rms_px"], 1.0)
            self.assertAlmostEqual(sum(p["coverage"]), 1.0, places=5)
            self.assertGreater(p["mask_fraction"], 0.15)
            self.assertIsNotNone(p["alpha_rms_deg"])
            self.assertLess(p["simulated_homography_error_px"], 0.3)
            self.assertTrue((self.pairs / "report" / ("pose-%03d.png" % p["index"])).is_file())
        # rolls over 0-180 put truth angles into every 15-degree bin
        self.assertTrue(all(c > 0.01 for c in rep["coverage"]), rep["coverage"])
        self.assertEqual(rep["s0_matching"]["method"], "fit")
        self.assertIn("histogram", rep["s0_matching"]["why"])
        for name in ("coverage.png", "alpha.png"):
            self.assertIsNotNone(cv2.imread(str(self.pairs / "report" / name)))

    def subset(self, name, poses):
        """A copy of the session with only `poses` listed in its session.json."""
        d = Path(self.tmp.name) / name / "session"
        shutil.copytree(self.session, d)
        j = json.loads((d / "session.json").read_text())
        j["poses"] = [p for p in j["poses"] if p["index"] in poses]
        (d / "session.json").write_text(json.dumps(j))
        return d

    def test_saturated_pixels_are_masked(self):
        # pose 0's image capture with a saturated blob: masked (3x3 around it), the rest unchanged
        tmp = Path(self.tmp.name) / "sat"
        self.subset("sat", (0,))
        cap = S.capture_dir(tmp / "session", 0, "image", 0) / "raw.png"
        codes = cv2.imread(str(cap), cv2.IMREAD_UNCHANGED)
        t_s0, _, inside, _ = self.truth[0]
        ys, xs = np.nonzero(inside)
        cy, cx = int(np.median(ys)), int(np.median(xs))
        codes[cy - 5:cy + 5, cx - 5:cx + 5] = 4095
        cv2.imwrite(str(cap), codes)
        GT.process(tmp / "session", tmp / "pairs", GT.Options(alpha_deg=self.report["alpha_deg"], pictures=False))
        mask = cv2.imread(str(tmp / "pairs" / "train" / "pose-000" / "mask.png"), cv2.IMREAD_UNCHANGED)
        self.assertTrue((mask[cy - 6:cy + 6, cx - 6:cx + 6] == 0).all())
        rep = json.loads((tmp / "pairs" / "report.json").read_text())
        self.assertGreater(rep["poses"][0]["masked"]["saturated"], 0)

    def test_the_papers_cdf_matching_is_measured_against_the_fit(self):
        # poses 0-2 with --s0-matching cdf: the paper's histogram matching of the remapped image
        # to the noisy observed S0; the default fit must be better (and within 1%)
        out = Path(self.tmp.name) / "cdf" / "pairs"
        GT.process(self.subset("cdf", (0, 1, 2)), out, GT.Options(alpha_deg=self.report["alpha_deg"], s0_matching="cdf",
                                                 pictures=False))
        errs = []
        for k in (0, 1, 2):
            t_s0, _, _, _ = self.truth[k]
            mask = cv2.imread(str(self.pose_dir(k) / "mask.png"), cv2.IMREAD_UNCHANGED) == 255
            e = []
            for root in (self.pairs, out):
                s0 = cv2.imread(str(root / "train" / ("pose-%03d" % k) / "truth_s0.tiff"), cv2.IMREAD_UNCHANGED)
                e.append(float(np.abs(s0[mask] - t_s0[mask]).mean() / t_s0[mask].mean()))
            errs.append(e)
        print("lcd-truth: S0 error, fit vs the paper's CDF matching (poses 0-2): %s"
              % ", ".join("%.4f vs %.4f" % tuple(e) for e in errs))
        self.assertLess(np.mean([e[0] for e in errs]), np.mean([e[1] for e in errs]))


class LcdTruthWithSensorImperfections(unittest.TestCase):
    """Another screen (alpha -50 deg, gamma 2.5, gain 0.6) seen by a camera with polariser
    offsets and crosstalk (the issue's fine-tuning case): the truth must still be the screen's,
    not the camera's. 6 poses, rolls over 0-180."""

    def test_alpha_aolp_and_s0_hold_under_offsets_and_crosstalk(self):
        physics = dict(alpha_deg=-50.0, gain=0.6, black=0.03, gamma=2.5, ambient=0.08,
                       offsets_deg=(1.0, -1.0, 0.5, -0.5), crosstalk=0.05)
        poses = [(12.0 + 30 * k, (5, 20, 12)[k % 3], 60 * k) for k in range(6)]
        with tempfile.TemporaryDirectory() as tmp:
            truth = make_session(Path(tmp) / "s", poses=poses, hidden=(), physics=physics, seed=9)
            rep = GT.process(Path(tmp) / "s", Path(tmp) / "p", GT.Options(held_out_every=0, pictures=False))
            err = abs((rep["alpha_deg"] - physics["alpha_deg"] + 90) % 180 - 90)
            maes, s0_errs = [], []
            for k in range(len(poses)):
                d = Path(tmp) / "p" / "train" / ("pose-%03d" % k)
                t_s0, t_aolp, _, _ = truth[k]
                mask = cv2.imread(str(d / "mask.png"), cv2.IMREAD_UNCHANGED) == 255
                aolp = cv2.imread(str(d / "truth_aolp.tiff"), cv2.IMREAD_UNCHANGED)
                s0 = cv2.imread(str(d / "truth_s0.tiff"), cv2.IMREAD_UNCHANGED)
                maes.append(float(aolp_error_deg(aolp[mask], t_aolp[mask]).mean()))
                s0_errs.append(float(np.abs(s0[mask] - t_s0[mask]).mean() / t_s0[mask].mean()))
        fs = rep["filters"]
        print("lcd-truth with offsets 1,-1,0.5,-0.5 deg and crosstalk 0.05: alpha error %.4f deg; AoLP MAE max "
              "%.4f deg; S0 error max %.4f; filters fitted: %s" % (err, max(maes), max(s0_errs), ", ".join(
                  "%s: %+.3f deg, modulation %.4f" % (k, v["offset_deg"], v["modulation"]) for k, v in fs.items())))
        # the camera's filters come out of the response fit: offsets as simulated, modulation 1 - crosstalk
        for k, off in zip(("0", "45", "90", "135"), physics["offsets_deg"]):
            self.assertLess(abs(fs[k]["offset_deg"] - off), 0.1, fs)
            self.assertLess(abs(fs[k]["modulation"] - (1 - physics["crosstalk"])), 0.01, fs)
        self.assertLess(err, 0.2)
        self.assertLess(max(maes), 0.5)
        self.assertLess(max(s0_errs), 0.008)


class Pieces(unittest.TestCase):
    def test_naive_stokes_in_every_phase(self):
        from training.lcd import stokes
        rng = np.random.default_rng(8)
        for phase in ((0, 0), (1, 0), (0, 1), (1, 1)):
            s0 = np.full((24, 30), 0.6, np.float32)
            a = np.full_like(s0, 0.7)
            d = np.full_like(s0, 0.5)
            m = synthetic.mosaic_from_stokes(s0, a, d, phase)
            got = stokes.naive_s0_aolp_dolp(m, phase)
            for want, g in zip((s0, a, d), got):
                self.assertLess(float(np.abs(g - want).max()), 1e-5, phase)
            wrong = ((phase[0] + 1) % 2, phase[1])
            self.assertGreater(float(np.abs(stokes.naive_s0_aolp_dolp(m, wrong)[1] - a).max()), 0.5)
        meta = lambda **k: {"mosaic_phase": k}
        self.assertEqual(stokes.phase_from_metadata(meta(top_left="FILTER_ANGLE_90")), (0, 0))
        self.assertEqual(stokes.phase_from_metadata(meta(dx=1, dy=1, top_left="FILTER_ANGLE_0")), (1, 1))
        self.assertEqual(stokes.phase_from_metadata(meta(top_left="FILTER_ANGLE_135")), (0, 1))
        for bad in (meta(dx=2), meta(dx=1, top_left="FILTER_ANGLE_90"), meta(top_left="X"), {"mosaic_phase": 3}):
            with self.assertRaises(stokes.PhaseError):
                stokes.phase_from_metadata(bad)
        del rng

    def test_jacobian_against_finite_differences(self):
        from training.lcd import alpha_fit
        h = pose_homography(SCREEN, SENSOR, 33, 18, 70)
        u, v = np.array([100.0, 900.0, 1800.0]), np.array([50.0, 600.0, 1000.0])
        pt = lambda uu, vv: (lambda w: ((h[0] @ [uu, vv, 1]) / w, (h[1] @ [uu, vv, 1]) / w))(h[2] @ [uu, vv, 1])
        xs, ys = zip(*[pt(a, b) for a, b in zip(u, v)])
        ju, jv = alpha_fit.homography_jacobian(h, np.array(xs), np.array(ys))
        for k in range(3):
            e = 1e-3
            du = (np.array(pt(u[k] + e, v[k])) - np.array(pt(u[k] - e, v[k]))) / (2 * e)
            dv = (np.array(pt(u[k], v[k] + e)) - np.array(pt(u[k], v[k] - e))) / (2 * e)
            # only the direction matters for the AoLP; the scale here is exact too
            self.assertLess(float(np.abs(ju[k] - du).max()), 1e-6)
            self.assertLess(float(np.abs(jv[k] - dv).max()), 1e-6)

    def test_alpha_fit_near_the_wrap_and_with_noise(self):
        from training.lcd import alpha_fit
        rng = np.random.default_rng(12)
        for alpha in (0.3, 179.8, 91.0):
            poses = []
            for k, roll in enumerate((10, 70, 130)):
                h = pose_homography(SCREEN, SENSOR, roll, 15, 40 * k)
                x, y = rng.uniform(150, 500, 3000), rng.uniform(100, 400, 3000)
                ju, jv = alpha_fit.homography_jacobian(h, x, y)
                a = alpha_fit.model_aolp(alpha, ju, jv) + rng.normal(0, np.radians(2), 3000)
                a[:100] = rng.uniform(-np.pi / 2, np.pi / 2, 100)      # outliers
                poses.append(alpha_fit.PoseSamples("p%d" % k, ju, jv, a))
            fit = alpha_fit.fit_alpha(poses, outlier_deg=3.0)
            err = abs((fit.alpha_deg - alpha + 90) % 180 - 90)
            self.assertLess(err, 0.1, (alpha, fit.alpha_deg))
            self.assertLess(fit.rms_deg, 2.5)
            self.assertLess(fit.pixels, fit.pixels_offered)
        with self.assertRaises(ValueError):
            alpha_fit.fit_alpha([alpha_fit.PoseSamples("e", np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))])

    def test_response_fit_on_a_noisy_mosaic(self):
        rng = np.random.default_rng(4)
        p = cv2.resize(rng.uniform(0, 1, (40, 50)).astype(np.float32), (200, 160), interpolation=cv2.INTER_CUBIC)
        p = np.clip(p, 0, 1)
        f = lambda q: 0.7 * q ** 2.4
        a = np.full(p.shape, 0.4)
        theta = synthetic.filter_angles(p.shape, (0, 1))
        clean = 0.5 * f(p) * (1 + np.cos(2 * (a - np.radians(theta))))
        noisy = clean + rng.normal(0, 0.02, p.shape)
        r = GT.fit_response(noisy, p, np.cos(2 * a), np.sin(2 * a), theta, np.ones(p.shape, bool))
        self.assertTrue(np.all(np.diff(r.values) >= -1e-12))
        err = np.abs(r(p) - f(p)).mean() / f(p).mean()
        self.assertLess(err, 0.01)
        with self.assertRaises(GT.TruthError):
            GT.fit_response(noisy, np.full(p.shape, 0.5, np.float32), np.cos(2 * a), np.sin(2 * a), theta,
                            np.ones(p.shape, bool))


class HostileSessions(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.good = Path(cls.tmp.name) / "good"
        make_session(cls.good, poses=POSES[:1], hidden=(), seed=3, frames=2)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def copy(self, name):
        d = Path(self.tmp.name) / name
        shutil.copytree(self.good, d)
        return d

    def expect(self, session, *needles, opts=None):
        with self.assertRaises(GT.TruthError) as e:
            GT.process(session, Path(str(session) + "-pairs"), opts or GT.Options(alpha_deg=30.0, pictures=False))
        for n in needles:
            self.assertIn(n, str(e.exception))
        return str(e.exception)

    def edit_json(self, path, fn):
        d = json.loads(path.read_text())
        fn(d)
        path.write_text(json.dumps(d))

    def test_the_good_one_runs(self):
        # two frames per image: the mosaic is the black-subtracted mean of the frames
        out = Path(self.tmp.name) / "good-pairs"
        rep = GT.process(self.good, out, GT.Options(alpha_deg=30.0, pictures=False))
        self.assertEqual(rep["poses_used"], 1)
        codes = {kind: np.mean([cv2.imread(str(S.capture_dir(self.good, 0, kind, f) / "raw.png"), cv2.IMREAD_UNCHANGED)
                                .astype(np.float64) for f in (0, 1)], axis=0) for kind in ("image", "black")}
        m = cv2.imread(str(out / "train" / "pose-000" / "mosaic.tiff"), cv2.IMREAD_UNCHANGED)
        want = np.clip((codes["image"] - codes["black"]) / 4095.0, 0, None)
        self.assertLess(float(np.abs(m - want).max()), 1e-6)
        self.assertEqual(json.loads((out / "train" / "pose-000" / "meta.json").read_text())["frames_per_image"], 2)

    def test_missing_or_broken_session_json(self):
        d = self.copy("nojson")
        (d / "session.json").unlink()
        self.expect(d, "session.json", "no session.json")
        d = self.copy("badjson")
        (d / "session.json").write_text("{not json")
        self.expect(d, "session.json", "not JSON")

    def test_bad_board_field(self):
        d = self.copy("board")
        self.edit_json(d / "session.json", lambda j: j["board"].update(squares_x="nine"))
        self.expect(d, "session.json", "board", "squares_x")

    def test_board_for_another_screen(self):
        d = self.copy("screen")
        self.edit_json(d / "session.json", lambda j: j.update(screen_width=2560))
        self.expect(d, "2560")

    def test_missing_capture_and_bad_metadata(self):
        d = self.copy("nocap")
        (S.capture_dir(d, 0, "board", 0) / "raw.png").unlink()
        self.expect(d, "pose-000/board/00", "raw.png")
        d = self.copy("phase")
        self.edit_json(S.capture_dir(d, 0, "black", 0) / "metadata.json",
                       lambda j: j["mosaic_phase"].update(top_left="FILTER_ANGLE_7"))
        self.expect(d, "pose-000/black/00/metadata.json", "top_left", "FILTER_ANGLE_7")
        d = self.copy("bits")
        self.edit_json(S.capture_dir(d, 0, "image", 0) / "metadata.json", lambda j: j.update(pixel_bits=40))
        self.expect(d, "pose-000/image/00/metadata.json", "pixel_bits", "40")
        d = self.copy("camphase")
        self.edit_json(S.capture_dir(d, 0, "black", 0) / "metadata.json", lambda j: j.update(
            mosaic_phase={"top_left": "FILTER_ANGLE_90"}))
        self.expect(d, "pose-000/black/00/metadata.json", "camera.phase")

    def test_codes_above_the_bit_depth(self):
        d = self.copy("codes")
        p = S.capture_dir(d, 0, "image", 0) / "raw.png"
        c = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
        c[0, 0] = 5000
        cv2.imwrite(str(p), c)
        self.expect(d, "pose-000/image/00/raw.png", "5000", "12-bit")

    def test_shown_image_of_the_wrong_size_or_missing(self):
        d = self.copy("shown")
        cv2.imwrite(str(d / "shown" / "image-000.png"), np.zeros((10, 10), np.uint8))
        self.expect(d, "shown/image-000.png", "10x10", opts=GT.Options(pictures=False))
        d = self.copy("noboard")
        (d / "shown" / "board.png").unlink()
        self.expect(d, "shown/board.png")

    def test_frame_of_another_size(self):
        d = self.copy("size")
        p = S.capture_dir(d, 0, "black", 0) / "raw.png"
        cv2.imwrite(str(p), np.zeros((100, 100), np.uint16))
        self.expect(d, "pose-000", "differs")

    def test_existing_output_is_not_overwritten_without_asking(self):
        out = Path(self.tmp.name) / "existing"
        out.mkdir()
        (out / "something").write_text("x")
        with self.assertRaises(GT.TruthError) as e:
            GT.process(self.good, out, GT.Options(alpha_deg=30.0, pictures=False))
        self.assertIn("not empty", str(e.exception))
        # --overwrite replaces the pose directories an earlier run wrote, and refuses foreign files
        out2 = Path(self.tmp.name) / "again"
        GT.process(self.good, out2, GT.Options(alpha_deg=30.0, pictures=False))
        GT.process(self.good, out2, GT.Options(alpha_deg=30.0, pictures=False, overwrite=True))
        (out2 / "train" / "pose-000" / "notes.txt").write_text("mine")
        with self.assertRaises(GT.TruthError) as e:
            GT.process(self.good, out2, GT.Options(alpha_deg=30.0, pictures=False, overwrite=True))
        self.assertIn("notes.txt", str(e.exception))

    def test_bad_options(self):
        for o in (GT.Options(held_out_every=-1), GT.Options(saturation=2.0), GT.Options(alpha_deg=float("nan"))):
            with self.assertRaises(GT.TruthError):
                GT.process(self.good, Path(self.tmp.name) / "x", o)


if __name__ == "__main__":
    unittest.main()
