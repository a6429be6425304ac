"""The synthetic data generator: mosaicking convention, ranges, noise, quantisation,
determinism, and the held-out split."""
import unittest

import numpy as np

from training import sources, synthetic


def stokes_from_mosaic(m, phase=(0, 0)):
    ang = synthetic.filter_angles(m.shape, phase)
    i = {a: m[ang == a].reshape(m.shape[0] // 2, m.shape[1] // 2) for a in (0, 45, 90, 135)}
    s0 = i[0] + i[90]
    return s0, i[0] - i[90], i[45] - i[135], i


class Mosaicking(unittest.TestCase):
    def test_sensor_layout(self):
        a = synthetic.filter_angles((4, 4))
        np.testing.assert_array_equal(a[:2, :2], [[90, 45], [135, 0]])
        np.testing.assert_array_equal(synthetic.filter_angles((2, 2), (1, 0)), [[45, 90], [0, 135]])
        np.testing.assert_array_equal(synthetic.filter_angles((2, 2), (0, 1)), [[135, 0], [90, 45]])

    def test_constant_field_recovers_stokes(self):
        for aolp in (-1.2, -0.3, 0.0, 0.7, 1.5):
            s0, dolp = 1.6, 0.4
            f = lambda v: np.full((4, 6), v, np.float32)
            for phase in ((0, 0), (1, 1)):
                m = synthetic.mosaic_from_stokes(f(s0), f(aolp), f(dolp), phase)
                S0, S1, S2, i = stokes_from_mosaic(m, phase)
                np.testing.assert_allclose(S0, s0, atol=1e-6)
                np.testing.assert_allclose(i[45] + i[135], s0, atol=1e-6)
                np.testing.assert_allclose(0.5 * np.arctan2(S2, S1), aolp, atol=1e-5)
                np.testing.assert_allclose(np.hypot(S1, S2) / S0, dolp, atol=1e-5)
                # I_theta = 0.5 S0 (1 + DoLP cos 2(AoLP - theta))
                np.testing.assert_allclose(i[0], 0.5 * s0 * (1 + dolp * np.cos(2 * aolp)), atol=1e-6)

    def test_quantisation_levels_and_clipping(self):
        rng = np.random.default_rng(0)
        m = rng.uniform(-0.1, 1.1, (32, 32)).astype(np.float32)
        for bits in (8, 12):
            q, b, drawn = synthetic.add_noise_and_quantise(rng, m, noise=False, bits=bits)
            self.assertIsNone(drawn)
            levels = q * ((1 << bits) - 1)
            np.testing.assert_allclose(levels, np.round(levels), atol=1e-3)
            self.assertEqual(b, bits)
            self.assertGreaterEqual(q.min(), 0.0)
            self.assertLessEqual(q.max(), 1.0)

    def test_noise_follows_shot_and_read_model(self):
        rng = np.random.default_rng(1)
        flat = np.full((256, 256), 0.5, np.float32)
        noisy, _, (full_well, read) = synthetic.add_noise_and_quantise(rng, flat, noise=True, bits=0)
        sigma = float((noisy - flat).std())
        self.assertTrue(1500 <= full_well <= 20000 and 1 <= read <= 5, (full_well, read))
        # The spread is the drawn model's: sqrt(v / E + (r / E)^2) for v = 0.5.
        self.assertAlmostEqual(sigma, np.sqrt(0.5 / full_well + (read / full_well) ** 2), delta=0.02 * sigma)


class Samples(unittest.TestCase):
    def test_ranges_and_full_scale(self):
        peaks, kinds = [], set()
        for i in range(40):
            s = synthetic.make_sample("train", 3, i, (64, 64), photos=[])
            kinds.add(s.source.split(":")[0])
            self.assertEqual(s.mosaic.shape, (64, 64))
            self.assertEqual(s.mosaic.dtype, np.float32)
            self.assertTrue(0 <= s.mosaic.min() and s.mosaic.max() <= 1)
            self.assertTrue(np.all(s.aolp >= -np.pi / 2) and np.all(s.aolp < np.pi / 2))
            self.assertTrue(0 <= s.dolp.min() and s.dolp.max() <= 1)
            # noise-free I_theta of the truth never exceeds full scale
            clean = synthetic.mosaic_from_stokes(s.s0, s.aolp, s.dolp)
            self.assertLessEqual(float(clean.max()), 1.0 + 1e-5)
            peaks.append(float(s.s0.max()))
        self.assertGreater(max(peaks), 1.5, "S0 should reach towards full scale 2")
        self.assertLess(min(peaks), 0.5, "dim scenes too")
        self.assertEqual(kinds, {"dead-leaves", "gratings"})

    def test_deterministic_per_index(self):
        a = synthetic.make_sample("train", 7, 5, (32, 32), photos=[])
        b = synthetic.make_sample("train", 7, 5, (32, 32), photos=[])
        c = synthetic.make_sample("train", 7, 6, (32, 32), photos=[])
        d = synthetic.make_sample("held_out", 7, 5, (32, 32), photos=[])
        np.testing.assert_array_equal(a.mosaic, b.mosaic)
        self.assertFalse(np.array_equal(a.mosaic, c.mosaic))
        self.assertFalse(np.array_equal(a.mosaic, d.mosaic))

    def test_polarisation_edges_follow_intensity_edges(self):
        rng = np.random.default_rng(4)
        _, labels = sources.dead_leaves(rng, (64, 64))
        hits = 0
        for _ in range(30):
            aolp, dolp = synthetic.polarisation_fields(rng, (64, 64), labels)
            # piecewise fields that follow the labels are constant inside a label region
            inside = [np.ptp(dolp[labels == l]) for l in np.unique(labels)[:10]]
            hits += max(inside) == 0
        self.assertGreater(hits, 0)

    def test_batch_shapes(self):
        b = synthetic.make_batch("train", 0, 0, 3, (32, 48), photos=[])
        for k in ("mosaic", "s0", "aolp", "dolp"):
            self.assertEqual(b[k].shape, (3, 1, 32, 48))


class PhotoSplit(unittest.TestCase):
    def test_split_is_by_file_name_and_disjoint(self):
        train = {p[0] for p in sources.photo_paths("train")}
        held = {p[0] for p in sources.photo_paths("held_out")}
        self.assertFalse(train & held)
        self.assertEqual(train | held, {p[0] for p in sources.photo_paths("all")})
        self.assertTrue(sources.is_held_out("/a/b/" + "x.jpg") == sources.is_held_out("x.jpg"))

    def test_photo_crops(self):
        paths = sources.photo_paths("held_out")
        if not paths:
            self.skipTest("no photo packages installed (mate-backgrounds, lomiri-wallpapers)")
        photo = sources.load_photo(*paths[0])
        self.assertLessEqual(max(photo.pixels.shape), sources.PHOTO_LONG_SIDE)
        rng = np.random.default_rng(0)
        names = set()
        for i in range(5):
            s = synthetic.make_sample("held_out", 0, i, (64, 64), photos=[photo], kind_p=(1, 0, 0))
            names.add(s.source)
            self.assertTrue(0 <= s.mosaic.min() and s.mosaic.max() <= 1)
        self.assertEqual(names, {"photo:" + photo.name})
        img, _ = sources.photo_crop(rng, [photo], (48, 80))
        self.assertEqual(img.shape, (48, 80))


if __name__ == "__main__":
    unittest.main()
