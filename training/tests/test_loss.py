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


def masked_ssim_reference(a, b, valid, data_range):
    """ssim_reference's windows, only those entirely inside `valid` (NumPy)."""
    x = np.arange(11) - 5
    g = np.exp(-x * x / (2 * 1.5 ** 2))
    w = np.outer(g, g)
    w /= w.sum()
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    vals = []
    for i in range(a.shape[0] - 10):
        for j in range(a.shape[1] - 10):
            if not valid[i:i + 11, j:j + 11].all():
                continue
            pa, pb = a[i:i + 11, j:j + 11], b[i:i + 11, j:j + 11]
            ma, mb = (w * pa).sum(), (w * pb).sum()
            va = (w * pa * pa).sum() - ma * ma
            vb = (w * pb * pb).sum() - mb * mb
            cov = (w * pa * pb).sum() - ma * mb
            vals.append(((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2)))
    return float(np.mean(vals)), len(vals)


class MaskedLoss(unittest.TestCase):
    """A mask (1 = ground truth, 0 = none) takes its pixels out of L1, SSIM and L_A."""

    def setUp(self):
        g = torch.Generator().manual_seed(5)
        self.i = torch.rand(2, 1, 32, 40, generator=g) * 2
        self.ti = torch.clamp(self.i + 0.2 * torch.randn(2, 1, 32, 40, generator=g), 0, 2)
        phi = (torch.rand(2, 1, 32, 40, generator=g) - 0.5) * math.pi
        tphi = phi + 0.3 * torch.randn(2, 1, 32, 40, generator=g)
        m = model_file.ModelFile()
        _, self.uv = loss.targets(m, self.i, phi)
        _, self.tuv = loss.targets(m, self.ti, tphi)
        self.dolp = torch.rand(2, 1, 32, 40, generator=g)
        self.mask = torch.ones(2, 1, 32, 40)
        self.mask[..., :20] = 0  # the left half has no ground truth

    def corrupted(self):
        ti, tuv, dolp = self.ti.clone(), self.tuv.clone(), self.dolp.clone()
        ti[..., :20] = 1e6
        tuv[:, 0, :, :5] = float("nan")
        tuv[:, 1, :, 5:20] = -7.0
        dolp[..., :20] = 1.0
        return ti, tuv, dolp

    def test_truth_where_the_mask_is_zero_changes_nothing(self):
        before = [float(v) for v in loss.pfadn_loss(self.i, self.uv, self.ti, self.tuv, self.dolp, mask=self.mask)]
        ti, tuv, dolp = self.corrupted()
        after = [float(v) for v in loss.pfadn_loss(self.i, self.uv, ti, tuv, dolp, mask=self.mask)]
        self.assertEqual(before, after)
        self.assertTrue(all(math.isfinite(v) for v in after))
        # Without the mask the same corruption does change it (so the check above can fail).
        unmasked = float(loss.pfadn_loss(self.i, self.uv, ti, tuv.nan_to_num(0.0), dolp)[0])
        self.assertGreater(abs(unmasked - before[0]), 1.0)

    def test_prediction_where_the_mask_is_zero_gets_no_gradient(self):
        i, uv = self.i.clone().requires_grad_(True), self.uv.clone().requires_grad_(True)
        ti, tuv, dolp = self.corrupted()
        total, _, _ = loss.pfadn_loss(i, uv, ti, tuv, dolp, mask=self.mask)
        total.backward()
        self.assertEqual(float(i.grad[..., :20].abs().sum()), 0.0)
        self.assertEqual(float(uv.grad[..., :20].abs().sum()), 0.0)
        self.assertGreater(float(i.grad[..., 20:].abs().sum()), 0.0)
        self.assertGreater(float(uv.grad[..., 20:].abs().sum()), 0.0)

    def test_terms_are_the_papers_over_the_valid_pixels_and_windows(self):
        total, l_i, l_a = loss.pfadn_loss(self.i, self.uv, self.ti, self.tuv, self.dolp, mask=self.mask)
        a, b = self.i.numpy().astype(np.float64), self.ti.numpy().astype(np.float64)
        valid = self.mask.numpy() > 0.5
        l1 = np.abs(a - b)[valid].mean()
        sims, counts = zip(*(masked_ssim_reference(a[k, 0], b[k, 0], valid[k, 0], 2.0) for k in range(2)))
        ssim = sum(s * n for s, n in zip(sims, counts)) / sum(counts)  # pooled over the windows of the batch
        self.assertEqual(sum(counts), 2 * (32 - 10) * (20 - 10))
        self.assertAlmostEqual(float(l_i), 0.16 * l1 + 0.84 * (1 - ssim), places=5)
        per = ((self.uv - self.tuv) ** 2).sum(1, keepdim=True).numpy()
        angle = valid & (self.dolp.numpy() >= loss.DOLP_FLOOR)
        self.assertAlmostEqual(float(l_a), per[angle].mean(), places=5)
        self.assertAlmostEqual(float(total), 0.5 * float(l_i) + 0.5 * float(l_a), places=6)

    def test_a_mask_of_ones_is_the_unmasked_loss(self):
        ones = torch.ones_like(self.mask)
        masked = loss.pfadn_loss(self.i, self.uv, self.ti, self.tuv, self.dolp, mask=ones)
        plain = loss.pfadn_loss(self.i, self.uv, self.ti, self.tuv, self.dolp)
        for x, y in zip(masked, plain):
            self.assertAlmostEqual(float(x), float(y), places=6)

    def test_without_an_entirely_valid_window_ssim_is_left_out(self):
        mask = torch.zeros_like(self.mask)
        mask[..., ::2, :] = 1  # every other row: no 11x11 window entirely valid
        _, l_i, _ = loss.pfadn_loss(self.i, self.uv, self.ti, self.tuv, self.dolp, mask=mask)
        valid = mask.numpy() > 0.5
        l1 = np.abs(self.i.numpy() - self.ti.numpy())[valid].mean()
        self.assertAlmostEqual(float(l_i), 0.16 * l1, places=6)


if __name__ == "__main__":
    unittest.main()
