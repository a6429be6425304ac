"""The PFADN loss (paper, section "Loss Function"):

    L   = gamma * L_I + (1 - gamma) * L_A,                 gamma = 0.5
    L_I = (1 - beta) * |I - I^| + beta * (1 - SSIM(I, I^)), beta  = 0.84
    L_A = || A - A^ ||_2^2,   A = (cos 2 Phi, sin 2 Phi)

|.| and SSIM are means over the pixels; L_A sums the two components per pixel and averages
over the pixels. I is the network's raw intensity and A its normalised angle vector, and
the targets are expressed in the model's own units (intensity meaning, input scale, AoLP
sign: see targets()). SSIM is the Gaussian-window SSIM of Wang et al. (11x11, sigma 1.5,
K1 = 0.01, K2 = 0.03) over the 'valid' window positions, with the dynamic range L = 2 x
the intensity of a full-scale S0 (S0 reaches 2 of full scale).

One addition: where the true DoLP is below `dolp_floor` the angle is not recoverable from a
noisy mosaic (and the evaluation's masked AoLP MAE leaves it out), so those pixels do not
enter L_A. Their error is near-random, so left in they would dominate
L_A's gradient with noise. The default is the evaluation's mask, metrics.DOLP_MASK; runs
made before the floor was a recipe setting used LEGACY_DOLP_FLOOR.

A mask (recorded frames with mask.png or a truth_mask plane: 1 = the pixel has ground truth,
0 = none, e.g. outside an LCD screen) takes pixels out of both terms: the L1 term and L_A
average over the valid pixels only (L_A: valid and DoLP >= the floor), and SSIM averages over
the window positions whose 11x11 window is entirely valid. Whole windows rather than weights
per pixel because a window's SSIM is a statistic of all its pixels (means, variances,
covariance): one that holds pixels without truth has no defined value, and weighting those
pixels out would make it another statistic than Wang et al.'s. So the loss is the paper's
restricted to the valid region (SSIM's part of it eroded by 5 pixels), and neither the truth
nor the prediction at a masked pixel can change it: targets there are replaced by zeros before
anything is computed (NaN or garbage in them cannot leak into the loss or its gradient). Where
a batch has no entirely valid window the SSIM term is left out (counted as 0). mask=None (a
frame without a mask) computes exactly what the loss computed before masks existed.
"""
import math

import torch
import torch.nn.functional as F

from .metrics import DOLP_MASK

GAMMA = 0.5
BETA = 0.84
DOLP_FLOOR = DOLP_MASK
LEGACY_DOLP_FLOOR = 0.01


def _gaussian_1d(size=11, sigma=1.5, device=None):
    x = torch.arange(size, dtype=torch.float32, device=device) - (size - 1) / 2
    g = torch.exp(-x * x / (2 * sigma * sigma))
    return g / g.sum()


def ssim(a, b, data_range, size=11, sigma=1.5, k1=0.01, k2=0.03):
    """Mean SSIM of two (B, 1, H, W) tensors over the 'valid' window positions."""
    return ssim_map(a, b, data_range, size, sigma, k1, k2).mean()


def window_valid(mask, size=11):
    """(B, 1, H - size + 1, W - size + 1) bool: the window at each position holds only valid
    pixels of `mask` (B, 1, H, W), 1 = valid, 0 = not."""
    return -F.max_pool2d(-mask.float(), size, stride=1) > 0.5


def masked_ssim(a, b, mask, data_range, size=11, sigma=1.5, k1=0.01, k2=0.03):
    """Mean SSIM over the window positions whose window is entirely valid in `mask`; None when
    there is no such window."""
    valid = window_valid(mask, size)
    n = valid.sum()
    if int(n) == 0:
        return None
    s = ssim_map(a, b, data_range, size, sigma, k1, k2)
    return torch.where(valid, s, torch.zeros_like(s)).sum() / n


def ssim_map(a, b, data_range, size=11, sigma=1.5, k1=0.01, k2=0.03):
    """SSIM of two (B, 1, H, W) tensors at each 'valid' window position. The Gaussian window
    is applied as two 1-D passes to the five moment maps at once (the same sums as the 2-D
    window, much faster)."""
    g = _gaussian_1d(size, sigma, a.device)
    maps = torch.cat((a, b, a * a, b * b, a * b), dim=1)
    maps = F.conv2d(maps, g.view(1, 1, 1, size).repeat(5, 1, 1, 1), groups=5)
    maps = F.conv2d(maps, g.view(1, 1, size, 1).repeat(5, 1, 1, 1), groups=5)
    mu_a, mu_b, m_aa, m_bb, m_ab = maps.split(1, dim=1)
    c1 = (k1 * data_range) ** 2
    c2 = (k2 * data_range) ** 2
    saa = m_aa - mu_a * mu_a
    sbb = m_bb - mu_b * mu_b
    sab = m_ab - mu_a * mu_b
    return ((2 * mu_a * mu_b + c1) * (2 * sab + c2)) / ((mu_a * mu_a + mu_b * mu_b + c1) * (saa + sbb + c2))


def targets(model, s0, aolp):
    """Raw-output targets of a model (model_file.ModelFile) from physical truth: intensity
    = S0 / intensity_to_s0, angle vector = (cos 2 AoLP, aolp_sign * sin 2 AoLP)."""
    intensity = s0 / model.intensity_to_s0()
    u = torch.cos(2 * aolp)
    v = torch.sin(2 * aolp) * float(model.aolp_sign)
    return intensity, torch.cat((u, v), dim=1)


def pfadn_loss(intensity, uv, target_intensity, target_uv, dolp=None, intensity_full_scale=2.0,
               gamma=GAMMA, beta=BETA, dolp_floor=DOLP_FLOOR, mask=None):
    """Returns (total, L_I, L_A) as tensors. `mask` (B, 1, H, W), 1 = ground truth, 0 = none,
    or None (everywhere): see the module's docstring."""
    if mask is not None:
        return _masked_loss(intensity, uv, target_intensity, target_uv, dolp, intensity_full_scale, gamma, beta,
                            dolp_floor, mask)
    l1 = (intensity - target_intensity).abs().mean()
    l_i = (1 - beta) * l1 + beta * (1 - ssim(intensity, target_intensity, intensity_full_scale))
    per_pixel = ((uv - target_uv) ** 2).sum(dim=1, keepdim=True)
    if dolp is not None:
        mask = (dolp >= dolp_floor).float()
        l_a = (per_pixel * mask).sum() / torch.clamp(mask.sum(), min=1.0)
    else:
        l_a = per_pixel.mean()
    return gamma * l_i + (1 - gamma) * l_a, l_i, l_a


def _masked_loss(intensity, uv, target_intensity, target_uv, dolp, intensity_full_scale, gamma, beta, dolp_floor,
                 mask):
    valid = mask > 0.5
    zero = torch.zeros((), dtype=intensity.dtype)
    # Nothing of the truth at a masked pixel enters any sum (nor, through NaN, any gradient).
    target_intensity = torch.where(valid, target_intensity, zero)
    target_uv = torch.where(valid, target_uv, zero)
    w = valid.to(intensity.dtype)
    n = torch.clamp(w.sum(), min=1.0)
    l1 = (torch.where(valid, (intensity - target_intensity).abs(), zero)).sum() / n
    s = masked_ssim(intensity, target_intensity, valid, intensity_full_scale)
    l_i = (1 - beta) * l1 + (beta * (1 - s) if s is not None else 0.0)
    per_pixel = torch.where(valid, ((uv - target_uv) ** 2).sum(dim=1, keepdim=True), zero)
    if dolp is not None:
        w = w * (torch.where(valid, dolp, zero) >= dolp_floor).to(w.dtype)
    l_a = (per_pixel * w).sum() / torch.clamp(w.sum(), min=1.0)
    return gamma * l_i + (1 - gamma) * l_a, l_i, l_a


def psnr(a, b, peak=2.0):
    mse = float(((a - b) ** 2).mean())
    return math.inf if mse == 0 else 10 * math.log10(peak * peak / mse)
