"""The PyTorch network against an independent NumPy oracle written from the Keras
definitions (the authors' layer sequence, as daemon/demosaic/pfadn/tile_forward.h documents it),
and against the golden outputs of the authors' network where ../shared/golden is present."""
import json
import os
import unittest
from pathlib import Path

import numpy as np
import torch

from training import model_file, network_spec, pfadn_torch

torch.set_num_threads(1)
SHARED = Path(os.environ.get("POLAR_SHARED_DIR", "/work/shared"))


# ---------------------------------------------------------------------------------------
# NumPy oracle, HWC, Keras layouts, written literally from the layer definitions

def conv_valid_stride2(x, k, b):
    """Keras Conv2D 2x2, stride 2, 'valid'. x (H, W, C), k [2, 2, C, O]."""
    h, w = x.shape[0] // 2, x.shape[1] // 2
    out = np.zeros((h, w, k.shape[3]))
    for i in range(h):
        for j in range(w):
            patch = x[2 * i:2 * i + 2, 2 * j:2 * j + 2]
            out[i, j] = np.einsum("yxc,yxco->o", patch, k) + b
    return out


def keras_mconv(t, r, c, k, b):
    """MConv(T, r, c): crop r rows / c columns, conv 2x2 stride 2 + ReLU, upsample nearest
    x2, zero-pad back (r before, r after), second-to-last row/column duplicated into the
    last, mask to parity (r, c)."""
    H, W = t.shape[:2]
    y = np.maximum(conv_valid_stride2(t[r:, c:], k, b), 0)
    y = y.repeat(2, axis=0).repeat(2, axis=1)
    full = np.zeros((H, W, y.shape[2]))
    full[r:r + y.shape[0], c:c + y.shape[1]] = y
    if r:
        full[H - 1] = full[H - 2]
    if c:
        full[:, W - 1] = full[:, W - 2]
    mask = np.zeros((H, W, 1))
    mask[r::2, c::2] = 1
    return full * mask


def keras_mconv_block(t, tensors, block):
    out = 0
    for r in (0, 1):
        for c in (0, 1):
            name = network_spec.mosaic_layer_name(block, r, c)
            out = out + keras_mconv(t, r, c, tensors[name + ".kernel"], tensors[name + ".bias"])
    return out


def conv_same(x, k, b, relu):
    kh = k.shape[0]
    p = (kh - 1) // 2
    xp = np.pad(x, ((p, p), (p, p), (0, 0)))
    H, W = x.shape[:2]
    out = np.zeros((H, W, k.shape[3])) + b
    for ky in range(kh):
        for kx in range(kh):
            out += np.einsum("hwc,co->hwo", xp[ky:ky + H, kx:kx + W], k[ky, kx])
    return np.maximum(out, 0) if relu else out


def transposed_conv_tf_same(x, k, b):
    """Conv2DTranspose 5x5 stride 2 'same': full(2i + ky, 2j + kx) += x(i, j) . w[ky, kx],
    full size 2n + 3, output = full[1 : 1 + 2n]."""
    n, m = x.shape[:2]
    full = np.zeros((2 * n + 3, 2 * m + 3))
    for i in range(n):
        for j in range(m):
            full[2 * i:2 * i + 5, 2 * j:2 * j + 5] += np.einsum("yxoc,c->yx", k, x[i, j])
    return full[1:1 + 2 * n, 1:1 + 2 * m] + b[0]


def bilinear_x2_half_pixel(x):
    def axis(n):
        idx0, idx1, f = [], [], []
        for o in range(2 * n):
            s = (o + 0.5) / 2 - 0.5
            fl = np.floor(s)
            idx0.append(int(max(fl, 0)))
            idx1.append(int(min(fl + 1, n - 1)))
            f.append(s - fl)
        return np.array(idx0), np.array(idx1), np.array(f)
    y0, y1, fy = axis(x.shape[0])
    x0, x1, fx = axis(x.shape[1])
    rows = x[y0] + (x[y1] - x[y0]) * fy[:, None, None]
    return rows[:, x0] + (rows[:, x1] - rows[:, x0]) * fx[None, :, None]


def numpy_pfadn(mosaic, t):
    x = mosaic[:, :, None].astype(np.float64)
    t0 = keras_mconv_block(x, t, 0)
    t1 = keras_mconv_block(t0, t, 1)
    cube = np.concatenate([t1[::2, ::2], t1[1::2, ::2], t1[::2, 1::2], t1[1::2, 1::2]], axis=2)
    a = conv_same(cube, t["int.shrink.kernel"], t["int.shrink.bias"], True)
    for i in range(1, 5):
        a = conv_same(a, t["int.map%d.kernel" % i], t["int.map%d.bias" % i], True)
    a = conv_same(a, t["int.expand.kernel"], t["int.expand.bias"], True)
    intensity = transposed_conv_tf_same(a, t["int.deconv.kernel"], t["int.deconv.bias"])
    g = conv_same(cube, t["ang.reduce.kernel"], t["ang.reduce.bias"], True)
    g = conv_same(g, t["ang.conv1.kernel"], t["ang.conv1.bias"], True)
    g = conv_same(g, t["ang.conv2.kernel"], t["ang.conv2.bias"], True)
    g = bilinear_x2_half_pixel(g)
    u = conv_same(g, t["ang.head_u.kernel"], t["ang.head_u.bias"], False)[:, :, 0]
    v = conv_same(g, t["ang.head_v.kernel"], t["ang.head_v.bias"], False)[:, :, 0]
    n = np.sqrt(np.maximum(u * u + v * v, 1e-12))
    return intensity, u / n, v / n


class NetworkSemantics(unittest.TestCase):
    def setUp(self):
        self.net = pfadn_torch.random_network(11)
        self.tensors = {k: v.astype(np.float64) for k, v in pfadn_torch.export_tensors(self.net).items()}

    def run_both(self, mosaic):
        with torch.no_grad():
            i, uv = self.net(torch.from_numpy(mosaic.astype(np.float32))[None, None])
        ref = numpy_pfadn(mosaic, self.tensors)
        return (i[0, 0].numpy(), uv[0, 0].numpy(), uv[0, 1].numpy()), ref

    def test_whole_network_matches_keras_oracle(self):
        rng = np.random.default_rng(5)
        for h, w in ((16, 20), (10, 6), (4, 4)):
            mosaic = rng.uniform(0, 1, (h, w))
            (ti, tu, tv), (ri, ru, rv) = self.run_both(mosaic)
            self.assertEqual(ti.shape, (h, w))
            np.testing.assert_allclose(ti, ri, atol=2e-5, err_msg="intensity %dx%d" % (w, h))
            np.testing.assert_allclose(tu, ru, atol=2e-5, err_msg="u %dx%d" % (w, h))
            np.testing.assert_allclose(tv, rv, atol=2e-5, err_msg="v %dx%d" % (w, h))

    def test_last_row_and_column_follow_the_border_rule(self):
        # Block 0 alone: the last row/column repeat the same-parity pixel two back.
        rng = np.random.default_rng(1)
        x = torch.from_numpy(rng.uniform(0, 1, (1, 1, 8, 10)).astype(np.float32))
        with torch.no_grad():
            t = self.net.block0(x)[0].numpy()
        np.testing.assert_array_equal(t[:, 7, 0::2], t[:, 5, 0::2])
        np.testing.assert_array_equal(t[:, 0::2, 9], t[:, 0::2, 7])
        np.testing.assert_array_equal(t[:, 7, 9], t[:, 5, 7])
        ref = keras_mconv_block(x[0, 0].numpy()[:, :, None].astype(np.float64), self.tensors, 0)
        np.testing.assert_allclose(t.transpose(1, 2, 0), ref, atol=1e-5)

    def test_transposed_conv_is_tf_same(self):
        rng = np.random.default_rng(2)
        x = rng.normal(0, 1, (5, 7, 64))
        k = self.tensors["int.deconv.kernel"]
        b = self.tensors["int.deconv.bias"]
        with torch.no_grad():
            y = pfadn_torch.transposed_conv_same(torch.from_numpy(x.transpose(2, 0, 1)[None].astype(np.float32)),
                                                 self.net.int_deconv.weight, self.net.int_deconv.bias)
        np.testing.assert_allclose(y[0, 0].numpy(), transposed_conv_tf_same(x, k, b), atol=2e-5)

    def test_weights_round_trip_through_keras_layout(self):
        other = pfadn_torch.load_weights(pfadn_torch.PFADN(), model_file.ModelFile(
            tensors={k: v.astype(np.float32) for k, v in self.tensors.items()}))
        x = torch.rand(1, 1, 12, 12)
        with torch.no_grad():
            a, b = self.net(x), other(x)
        self.assertTrue(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]))

    def test_odd_size_is_rejected(self):
        with self.assertRaises(ValueError):
            self.net(torch.zeros(1, 1, 9, 10))

    def test_units_and_phase_handling(self):
        m = model_file.ModelFile(tensors=pfadn_torch.export_tensors(self.net), aolp_sign=-1,
                                 intensity_meaning="half_s0", input_scale=2.0)
        rng = np.random.default_rng(3)
        mosaic = rng.uniform(0, 0.5, (12, 16)).astype(np.float32)
        p = pfadn_torch.demosaic(self.net, m, mosaic)
        with torch.no_grad():
            i, uv = self.net(torch.from_numpy(mosaic)[None, None] * 2.0)
        np.testing.assert_allclose(p["s0"], np.maximum(i[0, 0].numpy() * 2.0 / 2.0, 0), atol=1e-6)
        expected = -0.5 * np.arctan2(uv[0, 1].numpy(), uv[0, 0].numpy())
        np.testing.assert_allclose(p["aolp"], pfadn_torch.wrap_aolp(expected), atol=1e-6)
        self.assertTrue(np.all(p["aolp"] >= -np.pi / 2) and np.all(p["aolp"] < np.pi / 2))
        # Another phase: reflect-101 pad by one pixel and crop, as the engine does.
        q = pfadn_torch.demosaic(self.net, m, mosaic, phase=(1, 0))
        padded = np.pad(mosaic, ((0, 0), (1, 1)), mode="reflect")
        r = pfadn_torch.demosaic(self.net, m, padded)
        np.testing.assert_allclose(q["s0"], r["s0"][:, 1:-1], atol=1e-6)


@unittest.skipUnless((SHARED / "golden" / "index.json").is_file(),
                     "golden outputs not found under %s/golden (POLAR_SHARED_DIR)" % SHARED)
class GoldenOutputs(unittest.TestCase):
    """Raw outputs of the authors' network on the golden mosaics, with weights imported by
    polarctl (skipped without polarctl or the weight files)."""

    def test_matches_golden(self):
        from training import engine_cli
        import cv2
        import tempfile
        if not engine_cli.available():
            self.skipTest("polarctl not found at %s (set POLAR_BUILD_DIR)" % engine_cli.polarctl_path())
        index = json.loads((SHARED / "golden" / "index.json").read_text())
        with tempfile.TemporaryDirectory() as d:
            nets = {}
            for case in index:
                h5 = SHARED / "models" / case["weights"]
                if not h5.is_file():
                    continue
                if case["weights"] not in nets:
                    out = Path(d) / (h5.stem + ".pfadn")
                    engine_cli.import_keras(h5, out)
                    m = model_file.load_model_file(out)
                    nets[case["weights"]] = (pfadn_torch.load_weights(pfadn_torch.PFADN(), m), m)
                net, m = nets[case["weights"]]
                mosaic = cv2.imread(str(SHARED / "golden" / case["input"]), cv2.IMREAD_UNCHANGED) / 255.0
                p = pfadn_torch.demosaic(net, m, mosaic)
                for ours, key in (("raw_intensity", "intensity"), ("u", "u"), ("v", "v")):
                    golden = cv2.imread(str(SHARED / "golden" / case[key]), cv2.IMREAD_UNCHANGED)
                    err = float(np.abs(p[ours] - golden).max())
                    self.assertLess(err, 1e-5, "%s %s %s" % (case["input"], case["weights"], key))
            if not nets:
                self.skipTest("no golden weight files under %s/models" % SHARED)


if __name__ == "__main__":
    unittest.main()
