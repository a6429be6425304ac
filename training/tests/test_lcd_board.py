"""The LCD method's ChArUco board (training/lcd/board.py): the spec round-trips and bad ones are
refused naming the field; the rendered board has its corners where the spec says; detect_board
finds it imaged by a known homography (in-plane rotation 0-180 deg, tilt up to 20 deg, a
640x512 sensor with the screen over ~60% of its width, noisy 12-bit mosaics) and its homography
puts the corners within a fraction of a pixel of the truth, with the +0.5 centre convention
(a half-pixel error would show). A blank screen is not detected.

The rendering helpers here (pose_homography, sample_screen) are the test's own implementation of
the geometry of docs/lcd-calibration.md ("Conventions"), independent of training/lcd; test_lcd_truth.py uses them too."""
import math
import unittest

import cv2
import numpy as np

from training import synthetic
from training.lcd import board as B
from training.lcd import stokes

SCREEN = (1920, 1080)
SENSOR = (640, 512)


def pose_homography(screen, sensor, roll_deg, tilt_deg, tilt_dir_deg, cover=0.6, focal=1.3, shift=(0.0, 0.0)):
    """Screen -> sensor homography (centre conventions) of a pinhole camera looking at the
    screen's centre: the screen rolled by roll_deg about the optical axis, tilted by tilt_deg
    about an in-plane axis at tilt_dir_deg, its width `cover` of the sensor width when untilted;
    focal length focal x sensor width; `shift` moves the screen's centre (sensor pixels)."""
    sw, sh = screen
    w, h = sensor
    f = focal * w
    k = cover * w / sw                     # sensor px per screen px at the screen's distance
    r, t, d = (math.radians(v) for v in (roll_deg, tilt_deg, tilt_dir_deg))
    rz = np.array([[math.cos(r), -math.sin(r), 0], [math.sin(r), math.cos(r), 0], [0, 0, 1]])
    axis = np.array([math.cos(d), math.sin(d), 0.0])
    kx = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rt = np.eye(3) + math.sin(t) * kx + (1 - math.cos(t)) * kx @ kx
    rot = rt @ rz
    # world point of screen (u, v): rot @ [k (u - sw/2) / f', k (v - sh/2) / f', 0] at depth f (camera units = px)
    m = np.column_stack([rot[:, 0] * k, rot[:, 1] * k, -rot[:, 0] * k * sw / 2 - rot[:, 1] * k * sh / 2 + [0, 0, f]])
    kc = np.array([[f, 0, w / 2 + shift[0]], [0, f, h / 2 + shift[1]], [0, 0, 1]])
    hm = kc @ m
    return hm / hm[2, 2]


def project(h, pts):
    p = np.concatenate([np.asarray(pts, np.float64), np.ones((len(pts), 1))], axis=1) @ h.T
    return p[:, :2] / p[:, 2:3]


def preimages(h, sensor):
    """(u, v) screen coordinates of every sensor pixel centre (x + 0.5, y + 0.5)."""
    w, hh = sensor
    y, x = np.mgrid[0:hh, 0:w].astype(np.float64) + 0.5
    hi = np.linalg.inv(h)
    den = hi[2, 0] * x + hi[2, 1] * y + hi[2, 2]
    return (hi[0, 0] * x + hi[0, 1] * y + hi[0, 2]) / den, (hi[1, 0] * x + hi[1, 1] * y + hi[1, 2]) / den


def sample_screen(image, u, v):
    """Bilinear sample of a screen image (pixel (i, j) centred at (i + 0.5, j + 0.5)) at (u, v),
    edge pixels repeated; with cv2.remap on OpenCV's integer-centred indices u - 0.5, v - 0.5."""
    return cv2.remap(np.asarray(image, np.float32), (u - 0.5).astype(np.float32), (v - 0.5).astype(np.float32),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def board_capture(spec, h, rng, sensor=SENSOR, phase=(1, 0), gain=0.8, black=0.02, gamma=2.2, ambient=0.05,
                  alpha_deg=30.0, bits=12):
    """A 12-bit mosaic of the board on the screen (DoLP 1 at a fixed AoLP is enough here: S0 does
    not depend on it), with synthetic.py's shot/read noise; returns normalised codes."""
    u, v = preimages(h, sensor)
    inside = (u >= 0) & (u < spec.screen_width) & (v >= 0) & (v < spec.screen_height)
    p = sample_screen(B.render_board(spec).astype(np.float32) / 255.0, u, v)
    screen = np.where(inside, gain * (black + (1 - black) * p ** gamma), 0).astype(np.float32)
    s0 = screen + ambient
    dolp = screen / s0
    aolp = np.full(s0.shape, math.radians(alpha_deg), np.float32)
    m = synthetic.mosaic_from_stokes(s0, aolp, dolp, phase)
    m, _, _ = synthetic.add_noise_and_quantise(rng, m, noise=True, bits=bits)
    return m


class BoardSpecs(unittest.TestCase):
    def test_board_for_screen_fills_the_screen_and_round_trips(self):
        for w, h in ((1920, 1080), (1080, 1920), (2560, 1440), (800, 600)):
            s = B.board_for_screen(w, h)
            self.assertLessEqual(s.origin_x + s.squares_x * s.square_px, w)
            self.assertLessEqual(s.origin_y + s.squares_y * s.square_px, h)
            self.assertGreater(s.squares_x * s.square_px, 0.85 * w if w >= h * 1.3 else 0.6 * w)
            self.assertEqual(B.BoardSpec.from_dict(s.to_dict()), s)
            self.assertEqual(s.squares_x > s.squares_y, w > h)

    def test_bad_specs_name_the_field(self):
        good = B.board_for_screen(1920, 1080).to_dict()
        cases = [({"squares_x": 2}, "squares_x"), ({"squares_y": True}, "squares_y"), ({"square_px": "big"}, "square_px"),
                 ({"marker_px": 500.0}, "marker_px"), ({"dictionary": "DICT_9X9"}, "dictionary"),
                 ({"screen_width": 0}, "screen_width"), ({"origin_x": -1.0}, "origin_x"),
                 ({"origin_y": 900.0}, "origin_y"), ({"square_px": float("nan")}, "square_px"),
                 ({"squares_x": 30, "squares_y": 20, "square_px": 10.0, "marker_px": 7.0}, "dictionary")]
        for change, name in cases:
            with self.subTest(change=change):
                with self.assertRaises(B.BoardError) as e:
                    B.BoardSpec.from_dict({**good, **change}, where="session.json: field 'board'")
                self.assertIn(name, str(e.exception))
                self.assertIn("session.json", str(e.exception))
        d = dict(good)
        del d["dictionary"]
        with self.assertRaisesRegex(B.BoardError, "'dictionary' is missing"):
            B.BoardSpec.from_dict(d)
        with self.assertRaisesRegex(B.BoardError, "unknown field.*'colour'"):
            B.BoardSpec.from_dict({**good, "colour": 1})
        with self.assertRaisesRegex(B.BoardError, "not an object"):
            B.BoardSpec.from_dict([1, 2])

    def test_rendered_board_has_its_corners_where_the_spec_says(self):
        s = B.board_for_screen(1920, 1080)
        img = B.render_board(s)
        self.assertEqual(img.shape, (1080, 1920))
        self.assertEqual(img.dtype, np.uint8)
        # the top-left square is black, its right neighbour white; every inner corner at an exact
        # pixel edge: the four pixels around it alternate black/white
        x0, y0, q = int(s.origin_x), int(s.origin_y), int(s.square_px)
        self.assertEqual(img[y0 + 2, x0 + 2], 0)
        self.assertEqual(img[y0 + 2, x0 + q + 2], 255)
        self.assertEqual(img[y0 - 2, x0 - 2], 255)          # white margin
        for (cu, cv) in s.corner_screen_points():
            i, j = int(cu), int(cv)
            quad = [img[j - 1, i - 1], img[j - 1, i], img[j, i - 1], img[j, i]]
            self.assertEqual(quad[0], quad[3])
            self.assertEqual(quad[1], quad[2])
            self.assertNotEqual(quad[0], quad[1])

    def test_a_fractional_spec_renders_close_to_its_geometry(self):
        s = B.BoardSpec.from_dict({**B.board_for_screen(1000, 700).to_dict(), "square_px": 101.5, "origin_x": 20.25})
        img = B.render_board(s).astype(np.float32)
        corner = s.corner_screen_points()[0]
        # a column through the first inner corner's row of squares: the black->white edge at u
        row = img[int(s.origin_y + s.square_px / 2), :]
        edge = np.nonzero(np.diff((row > 127).astype(int)))[0]
        self.assertTrue(np.any(np.abs(edge + 1 - corner[0]) <= 1.0), (edge[:4], corner))


class Detection(unittest.TestCase):
    def test_detects_boards_at_all_rotations_tilts_and_low_resolution_noisy_captures(self):
        spec = B.board_for_screen(*SCREEN)
        shown = B.render_board(spec).astype(np.float32) / 255.0
        rng = np.random.default_rng(21)
        corner_err, refined_err = [], []
        for roll in np.linspace(0, 180, 7):
            for tilt, tdir in ((0, 0), (20, 0), (20, 90), (20, 225)):
                with self.subTest(roll=roll, tilt=tilt, tilt_dir=tdir):
                    h = pose_homography(SCREEN, SENSOR, roll, tilt, tdir, cover=0.6)
                    m = board_capture(spec, h, rng)
                    s0, _, _ = stokes.naive_s0_aolp_dolp(m, (1, 0))
                    det = B.detect_board(s0, spec)
                    self.assertIsNotNone(det)
                    self.assertGreaterEqual(det.corner_count, 24)
                    self.assertEqual(det.homography.shape, (3, 3))
                    true = project(h, det.screen_points)
                    self.assertLess(float(np.sqrt(np.mean(np.sum((det.sensor_points - true) ** 2, axis=1)))), 1.0)
                    self.assertLess(det.reprojection_rms_px, 1.0)
                    # the fitted homography at every board corner, against the true one
                    allc = spec.corner_screen_points()
                    err = float(np.linalg.norm(project(det.homography, allc) - project(h, allc), axis=1).max())
                    self.assertLess(err, 1.5)
                    h2, moved = B.refine_homography(s0, shown, spec, det.homography)
                    self.assertIsNotNone(moved)
                    err2 = float(np.linalg.norm(project(h2, allc) - project(h, allc), axis=1).max())
                    corner_err.append(err)
                    # square to the pixel grid a point-sampled board's edges are hard steps whose
                    # sub-pixel position is not observable; elsewhere ECC is nearly exact
                    if min(roll % 90, 90 - roll % 90) > 5:
                        refined_err.append(err2)
                        self.assertLess(err2, 0.25)
                    else:
                        self.assertLess(err2, 0.6)
        print("board: %d poses, worst corner error of the corner homography: median %.3f, max %.3f px; "
              "ECC-refined (off the axes) median %.3f, max %.3f px"
              % (len(corner_err), np.median(corner_err), max(corner_err), np.median(refined_err), max(refined_err)))
        self.assertLess(float(np.median(corner_err)), 0.5)
        self.assertLess(float(np.median(refined_err)), 0.05)

    def test_centre_convention_no_half_pixel_bias(self):
        spec = B.board_for_screen(*SCREEN)
        rng = np.random.default_rng(5)
        bias = []
        for roll in (10.0, 37.0, 71.0, 128.0, 163.0):
            h = pose_homography(SCREEN, SENSOR, roll, 8, 40, cover=0.7)
            m = board_capture(spec, h, rng)
            s0, _, _ = stokes.naive_s0_aolp_dolp(m, (1, 0))
            det = B.detect_board(s0, spec)
            bias.append(np.mean(det.sensor_points - project(h, det.screen_points), axis=0))
        bias = np.mean(bias, axis=0)
        print("board: mean corner offset (x, y) %.3f, %.3f px" % tuple(bias))
        self.assertLess(float(np.abs(bias).max()), 0.1)

    def test_blank_or_flat_images_are_not_detected(self):
        spec = B.board_for_screen(*SCREEN)
        rng = np.random.default_rng(3)
        self.assertIsNone(B.detect_board(np.zeros((512, 640), np.float32), spec))
        self.assertIsNone(B.detect_board(rng.normal(0.3, 0.01, (512, 640)).astype(np.float32), spec))
        with self.assertRaises(B.BoardError):
            B.detect_board(np.zeros((4, 5, 3), np.float32), spec)

    def test_another_spec_does_not_detect_this_board(self):
        spec = B.board_for_screen(*SCREEN)
        other = B.BoardSpec.from_dict({**spec.to_dict(), "dictionary": "DICT_6X6_50"})
        h = pose_homography(SCREEN, SENSOR, 30, 0, 0, cover=0.7)
        m = board_capture(spec, h, np.random.default_rng(4))
        s0, _, _ = stokes.naive_s0_aolp_dolp(m, (1, 0))
        self.assertIsNotNone(B.detect_board(s0, spec))
        self.assertIsNone(B.detect_board(s0, other))


if __name__ == "__main__":
    unittest.main()
