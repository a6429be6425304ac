"""The paper's loss: SSIM, the L1/SSIM/L2 combination, targets in the model's units."""
import math
import unittest

import numpy as np
import torch

from training import loss, metrics, model_file

torch.set_num_threads(1)


def ssim_reference(a, b, data_range):
    """Direct 2-D Gaussian-window SSIM over the valid window positions (NumPy)."""
    x = np.arange(11) - 5
    g = np.exp(-x * x / (2 * 1.5 ** 2))
    w = np.outer(g, g)
    w /= w.sum()
    h, wd = a.shape
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    vals = []
    for i in range(h - 10):
        for j in range(wd - 10):
            pa, pb = a[i:i + 11, j:j + 11], b[i:i + 11, j:j + 11]
            ma, mb = (w * pa).sum(), (w * pb).sum()
            va = (w * pa * pa).sum() - ma * ma
            vb = (w * pb * pb).sum() - mb * mb
            cov = (w * pa * pb).sum() - ma * mb
            vals.append(((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2)))
    return float(np.mean(vals))


class Loss(unittest.TestCase):
    def test_ssim_matches_direct_window(self):
        rng = np.random.default_rng(0)
        a = rng.uniform(0, 2, (24, 30))
        b = np.clip(a + rng.normal(0, 0.2, a.shape), 0, 2)
        t = lambda x: torch.from_numpy(x.astype(np.float32))[None, None]
        self.assertAlmostEqual(float(loss.ssim(t(a), t(b), 2.0)), ssim_reference(a, b, 2.0), places=4)
        self.assertAlmostEqual(float(loss.ssim(t(a), t(a), 2.0)), 1.0, places=5)

    def test_perfect_prediction_has_zero_loss(self):
        i = torch.rand(2, 1, 32, 32) * 2
        phi = (torch.rand(2, 1, 32, 32) - 0.5) * math.pi
        m = model_file.ModelFile()
        ti, tuv = loss.targets(m, i, phi)
        total, l_i, l_a = loss.pfadn_loss(ti, tuv, ti, tuv)
        self.assertAlmostEqual(float(total), 0.0, places=5)

    def test_weights_and_components(self):
        torch.manual_seed(0)
        ti = torch.rand(1, 1, 32, 32)
        pred = ti + 0.1
        tuv = torch.cat((torch.ones(1, 1, 32, 32), torch.zeros(1, 1, 32, 32)), 1)
        puv = torch.cat((torch.zeros(1, 1, 32, 32), torch.ones(1, 1, 32, 32)), 1)  # 90 deg off in 2*phi
        total, l_i, l_a = loss.pfadn_loss(pred, puv, ti, tuv)
        self.assertAlmostEqual(float(l_a), 2.0, places=5)  # |(1,0) - (0,1)|^2
        expected_li = (1 - 0.84) * 0.1 + 0.84 * (1 - float(loss.ssim(pred, ti, 2.0)))
        self.assertAlmostEqual(float(l_i), expected_li, places=5)
        self.assertAlmostEqual(float(total), 0.5 * expected_li + 0.5 * 2.0, places=5)

    def test_undefined_angle_is_not_trained(self):
        tuv = torch.cat((torch.ones(1, 1, 16, 32), torch.zeros(1, 1, 16, 32)), 1)
        puv = tuv.clone()
        puv[..., 16:] = -tuv[..., 16:]  # wrong where DoLP is 0
        dolp = torch.ones(1, 1, 16, 32)
        dolp[..., 16:] = 0
        i = torch.rand(1, 1, 16, 32)
        _, _, l_a = loss.pfadn_loss(i, puv, i, tuv, dolp)
        self.assertAlmostEqual(float(l_a), 0.0, places=6)

    def test_angle_floor_defaults_to_the_evaluations_mask_and_is_a_parameter(self):
        self.assertEqual(loss.DOLP_FLOOR, metrics.DOLP_MASK)
        tuv = torch.cat((torch.ones(1, 1, 16, 16), torch.zeros(1, 1, 16, 16)), 1)
        puv = -tuv  # |A - A^|^2 = 4 everywhere
        dolp = torch.full((1, 1, 16, 16), 0.03)
        dolp[..., 8:] = 0.5
        i = torch.rand(1, 1, 16, 16)
        # below the default floor: the DoLP-0.03 half is out, the other half's error is the mean
        self.assertAlmostEqual(float(loss.pfadn_loss(i, puv, i, tuv, dolp)[2]), 4.0, places=5)
        puv[..., 8:] = tuv[..., 8:]  # now only the DoLP-0.03 half is wrong
        self.assertAlmostEqual(float(loss.pfadn_loss(i, puv, i, tuv, dolp)[2]), 0.0, places=6)
        self.assertAlmostEqual(float(loss.pfadn_loss(i, puv, i, tuv, dolp, dolp_floor=0.01)[2]), 2.0, places=5)

    def test_targets_follow_model_conventions(self):
        s0 = torch.full((1, 1, 2, 2), 1.5)
        phi = torch.full((1, 1, 2, 2), 0.3)
        m = model_file.ModelFile(aolp_sign=-1, intensity_meaning="half_s0", input_scale=1.0)
        ti, tuv = loss.targets(m, s0, phi)
        self.assertAlmostEqual(float(ti[0, 0, 0, 0]), 0.75, places=6)
        self.assertAlmostEqual(float(tuv[0, 0, 0, 0]), math.cos(0.6), places=6)
        self.assertAlmostEqual(float(tuv[0, 1, 0, 0]), -math.sin(0.6), places=6)


if __name__ == "__main__":
    unittest.main()
