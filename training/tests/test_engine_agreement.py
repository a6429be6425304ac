"""The engine (`polarctl demosaic --method pfadn`) and the PyTorch network agree on the same
weights: S0 within 1e-4, AoLP within 0.01 degrees where DoLP > 0.02; also the smoke recipe
and the evaluation table, end to end through polarctl.

polarctl: $POLARCTL, else $POLAR_BUILD_DIR/client/polarctl, else <repo>/build/client/polarctl.
The authors' Keras files: $POLAR_SHARED_DIR/models/*.h5 (default /work/shared)."""
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np
import torch

from training import engine_cli, evaluate, model_file, pfadn_torch, synthetic, trainer

torch.set_num_threads(1)
REPO = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("POLAR_SHARED_DIR", "/work/shared"))
S0_TOLERANCE = 1e-4
AOLP_TOLERANCE_DEG = 0.01


def aolp_error_deg(a, b):
    d = np.fmod(np.abs(a.astype(np.float64) - b.astype(np.float64)), np.pi)
    return np.degrees(np.minimum(d, np.pi - d))


@unittest.skipUnless(engine_cli.available(),
                     "polarctl not found at %s: build it or set POLAR_BUILD_DIR" % engine_cli.polarctl_path())
class EngineAgreement(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        # several tiles (128) with uneven sizes; a noisy, quantised full-scale sample
        cls.sample = synthetic.make_sample("held_out", 9, 0, (200, 262), photos=[], peak_range=(0.9, 1.0))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check(self, path, phases=((0, 0), (1, 1))):
        m = model_file.load_model_file(path)
        net = pfadn_torch.load_weights(pfadn_torch.PFADN(), m)
        for phase in phases:
            ours = pfadn_torch.demosaic(net, m, self.sample.mosaic, phase)
            engine = engine_cli.demosaic(self.sample.mosaic, "pfadn", path, phase, threads=2, all_planes=True)
            s0_err = float(np.abs(ours["s0"] - engine["s0"]).max())
            mask = engine["dolp"] > 0.02
            self.assertGreater(mask.mean(), 0.3)
            aolp_err = float(aolp_error_deg(ours["aolp"], engine["aolp"])[mask].max())
            msg = "%s phase %s: S0 max err %.2e, AoLP max err %.2e deg" % (m.name, phase, s0_err, aolp_err)
            self.assertLessEqual(s0_err, S0_TOLERANCE, msg)
            self.assertLessEqual(aolp_err, AOLP_TOLERANCE_DEG, msg)
            np.testing.assert_array_equal(engine["intensity"], engine["s0"])
            for k in ("dolp", "s1", "s2"):
                self.assertLessEqual(float(np.abs(ours[k] - engine[k]).max()), 1e-4, "%s %s" % (msg, k))

    def test_random_weights_exported_by_training(self):
        path = Path(self.tmp.name) / "random.pfadn"
        trainer.export_model(pfadn_torch.random_network(21), trainer.default_conventions(), path, "random-21",
                             "seeded random weights", "none")
        self.check(path, phases=((0, 0), (1, 0), (0, 1), (1, 1)))

    def test_authors_weights_imported_by_polarctl(self):
        files = sorted((SHARED / "models").glob("*.h5")) if (SHARED / "models").is_dir() else []
        if not files:
            self.skipTest("no Keras weights under %s/models (POLAR_SHARED_DIR)" % SHARED)
        for h5 in files:
            out = Path(self.tmp.name) / (h5.stem + ".pfadn")
            engine_cli.import_keras(h5, out)
            self.check(out)

    def test_smoke_recipe(self):
        with tempfile.TemporaryDirectory() as d:
            r = subprocess.run([sys.executable, "-m", "training", "smoke", str(Path(d) / "run"), "--no-photos"],
                               cwd=REPO, capture_output=True, text=True, env=dict(os.environ, POLAR_NO_TCMALLOC="1"))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("engine ran the exported model", r.stdout)

    def test_evaluation_table(self):
        with tempfile.TemporaryDirectory() as d:
            model = Path(d) / "random.pfadn"
            trainer.export_model(pfadn_torch.random_network(1), trainer.default_conventions(), model, "random-1",
                                 "seeded random weights", "none")
            out = Path(d) / "accuracy.md"
            rows, text = evaluate.run(Path(d) / "set", out, count=2, size=(64, 64), models=[("Random", model)],
                                      include_default=False, keras_dir=None, log=lambda s: None)
            labels = [label for label, _ in rows]
            self.assertEqual(labels[:4], ["Superpixel", "Bilinear", "Bicubic", "IC"])
            self.assertIn("Random", labels)
            self.assertIn("| Bicubic |", out.read_text())
            by = dict(rows)
            self.assertEqual(by["Bicubic"]["images"], 2)
            # a random network is far worse than bilinear on the angle
            self.assertGreater(by["Random"]["aolp_mae_deg_masked"][0], by["Bilinear"]["aolp_mae_deg_masked"][0])
            # classical methods keep S0's scale; a random network does not, and is named for it
            for label in labels[:4]:
                self.assertAlmostEqual(by[label]["s0_gain"][0], 1.0, delta=evaluate.GAIN_TOLERANCE, msg=label)
            scale_section = out.read_text().split("## Intensity scale", 1)[1].split("##", 1)[0]
            self.assertIn("- Random: g = ", scale_section)
            self.assertNotIn("Bicubic", scale_section)
            # the set is reused when its parameters match
            again = evaluate.make_eval_set(Path(d) / "set", 2, (64, 64))
            self.assertEqual(len(again["images"]), 2)


if __name__ == "__main__":
    unittest.main()
