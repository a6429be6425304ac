"""Masked LCD pairs (training/lcd/evaluate.py, the masks of training/recorded.py and loss.py):
pairs made with `python3 -m training make-recorded` plus a mask.png each. Fine-tuning on them
ignores the truth outside the masks (the same weights whatever it is there); a 3-step
fine-tune runs; `lcd-evaluate` gives the figures NumPy computes by hand from the engine's
outputs over the mask, zero change for a model against itself, and errors naming the file."""
import json
import math
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import cv2
import numpy as np

from training import engine_cli, recorded

REPO = Path(__file__).resolve().parents[2]
DEFAULT_MODEL = REPO / "models" / "pfadn-default.pfadn"
PY = sys.executable


def make_pairs(directory, count=3, width=96, height=80, phase_dx=1, seed=7):
    """make-recorded frames plus masks: frame k's mask is 0 on its left (20 + 8k) columns and on
    a corner block, 255 elsewhere."""
    subprocess.run([PY, "-m", "training", "make-recorded", str(directory), "--count", str(count), "--width",
                    str(width), "--height", str(height), "--phase-dx", str(phase_dx), "--no-photos", "--seed",
                    str(seed)], check=True, cwd=REPO, capture_output=True)
    masks = {}
    for k, d in enumerate(sorted(Path(directory).iterdir())):
        mask = np.full((height, width), 255, np.uint8)
        mask[:, :20 + 8 * k] = 0
        mask[height - 24:, width - 30:] = 0
        cv2.imwrite(str(d / "mask.png"), mask)
        masks[d.name] = mask == 255
    return masks


def corrupt_outside_masks(directory, seed=1):
    """Overwrites truth_s0/aolp/dolp where mask.png is 0 with noise."""
    rng = np.random.default_rng(seed)
    for d in sorted(Path(directory).iterdir()):
        out = cv2.imread(str(d / "mask.png"), cv2.IMREAD_UNCHANGED) == 0
        for name, lo, hi in (("s0", 0.0, 50.0), ("aolp", -1.5, 1.5), ("dolp", 0.0, 1.0)):
            path = d / ("truth_%s.tiff" % name)
            plane = engine_cli.read_float_tiff(path)
            plane[out] = rng.uniform(lo, hi, int(out.sum())).astype(np.float32)
            engine_cli.write_float_tiff(path, plane)


class MaskedFineTuning(unittest.TestCase):
    def setUp(self):
        import torch
        torch.set_num_threads(1)
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)
        self.pairs = self.dir / "pairs"
        make_pairs(self.pairs, count=4)
        from training import model_file, pfadn_torch
        init = model_file.ModelFile(name="init", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(4)),
                                    provenance=model_file.Provenance(source="unit-test weights"))
        self.init = self.dir / "init.pfadn"
        model_file.save_model_file(init, self.init)

    def tearDown(self):
        self.tmp.cleanup()

    def finetune(self, out, data):
        from training import model_file, trainer
        r = trainer.Recipe(steps=3, batch=2, tile=32, checkpoint_every=3, validate_every=3, log_every=1,
                           photos=False, seed=11, init=str(self.init), recorded=str(data), lr=1e-3)
        result = trainer.train(self.dir / out, r, quiet=True)
        return result, model_file.load_model_file(self.dir / out / "model.pfadn")

    def test_three_steps_on_masked_pairs_ignore_the_truth_outside_the_masks(self):
        result, m = self.finetune("ft", self.pairs)
        self.assertEqual(result["step"], 3)
        self.assertTrue(all(math.isfinite(v) for v in result["validation"].values()))
        self.assertIn("4 of them with a mask", m.provenance.training_data)
        from training import model_file
        init = model_file.load_model_file(self.init)
        self.assertFalse(np.array_equal(m.tensors["int.map1.kernel"], init.tensors["int.map1.kernel"]))
        # The same run on the same pairs with garbage truth where the masks are 0: the same weights
        # and the same validation figures (computed inside the masks).
        corrupted = self.dir / "corrupted"
        shutil.copytree(self.pairs, corrupted)
        corrupt_outside_masks(corrupted)
        result2, m2 = self.finetune("ft2", corrupted)
        for k, v in m.tensors.items():
            np.testing.assert_array_equal(m2.tensors[k], v, err_msg=k)
        self.assertEqual(result2["validation"], result["validation"])
        # Without the masks the corruption is trained on: other weights (so the check above can fail).
        for d in corrupted.iterdir():
            (d / "mask.png").unlink()
        _, m3 = self.finetune("ft3", corrupted)
        self.assertFalse(np.array_equal(m3.tensors["int.map1.kernel"], m.tensors["int.map1.kernel"]))


def by_hand(planes, truth_s0, truth_aolp, truth_dolp, mask, border=8):
    """S0 PSNR (peak 2) and AoLP MAE in degrees (180-degree wrap, true DoLP >= 0.05) over the
    mask outside an 8-pixel border, written out in NumPy."""
    inner = np.zeros(mask.shape, bool)
    inner[border:-border, border:-border] = True
    k = mask & inner
    err = planes["intensity"].astype(np.float64) - truth_s0.astype(np.float64)
    psnr = 10 * np.log10(4.0 / np.mean(err[k] ** 2))
    d = np.abs(planes["aolp"].astype(np.float64) - truth_aolp.astype(np.float64)) % np.pi
    d = np.minimum(d, np.pi - d)
    sel = k & (truth_dolp >= 0.05)
    return psnr, np.degrees(d[sel].mean()), int(k.sum())


@unittest.skipUnless(engine_cli.available(), "polarctl not found at %s" % engine_cli.polarctl_path())
class LcdEvaluate(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = Path(cls.tmp.name)
        cls.pairs = cls.dir / "held-out"
        cls.masks = make_pairs(cls.pairs, count=3)
        cls.random = cls.dir / "random.pfadn"
        subprocess.run([PY, "-m", "training", "random-model", "-o", str(cls.random), "--seed", "3"], check=True,
                       cwd=REPO, capture_output=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_figures_are_numpys_over_the_mask(self):
        from training.lcd import evaluate
        models = [("before", DEFAULT_MODEL), ("after", self.random)]
        result = evaluate.evaluate_pairs(self.pairs, models, classical=True)
        rows = {label: qs for label, _, qs in result["rows"]}
        self.assertIn("Bilinear", rows)
        self.assertEqual([f[0] for f in result["frames"]], sorted(self.masks))
        expected = {label: [] for label in ("before", "after", "Bilinear")}
        for i, name in enumerate(sorted(self.masks)):
            frame = recorded.RecordedFrame(self.pairs / name)
            m, s0, aolp, dolp = frame.load()
            self.assertEqual(frame.phase, (1, 0))
            for label, method, model in (("before", "pfadn", DEFAULT_MODEL), ("after", "pfadn", self.random),
                                         ("Bilinear", "bilinear", None)):
                planes = engine_cli.demosaic(m, method, model, phase=frame.phase)
                psnr, mae, pixels = by_hand(planes, s0, aolp, dolp, self.masks[name])
                self.assertEqual(result["frames"][i][2], pixels)
                q = rows[label][i]
                self.assertAlmostEqual(q.s0_psnr_db, psnr, places=9, msg=(label, name))
                self.assertAlmostEqual(q.aolp_mae_deg_masked, mae, places=9, msg=(label, name))
                expected[label].append((psnr, mae))
        # The table: means over the frames, and after's change against before.
        text = evaluate.render(result)
        mean = {k: np.mean(v, axis=0) for k, v in expected.items()}
        for label in expected:
            self.assertIn("| %s | %.2f ± " % (label, mean[label][0]), text)
            self.assertIn(" | %.3f ± " % mean[label][1], text)
        base, ch = evaluate.changes(result)
        self.assertEqual(base, "before")
        self.assertEqual(len(ch), 1)
        label, d_db, d_deg, rel = ch[0]
        self.assertAlmostEqual(d_db, mean["after"][0] - mean["before"][0], places=9)
        self.assertAlmostEqual(d_deg, mean["after"][1] - mean["before"][1], places=9)
        self.assertAlmostEqual(rel, (mean["after"][1] - mean["before"][1]) / mean["before"][1], places=9)
        self.assertIn("| after | %+.3f | %+.3f | %+.1f%% |" % (d_db, d_deg, 100 * rel), text)
        # A random network is far worse than the default model (the figures are not all alike).
        self.assertGreater(d_deg, 5.0)

    def test_only_the_mask_counts(self):
        from training.lcd import evaluate
        corrupted = self.dir / "corrupted"
        if corrupted.exists():
            shutil.rmtree(corrupted)
        shutil.copytree(self.pairs, corrupted)
        corrupt_outside_masks(corrupted)
        models = [("before", DEFAULT_MODEL)]
        a = evaluate.evaluate_pairs(self.pairs, models, classical=False)
        b = evaluate.evaluate_pairs(corrupted, models, classical=False)
        self.assertEqual(a["rows"][0][2], b["rows"][0][2])
        for d in corrupted.iterdir():
            (d / "mask.png").unlink()
        c = evaluate.evaluate_pairs(corrupted, models, classical=False)
        self.assertEqual([f[3] for f in c["frames"]], [False] * 3)
        self.assertEqual([f[2] for f in c["frames"]], [(80 - 16) * (96 - 16)] * 3)
        self.assertLess(c["rows"][0][2][0].s0_psnr_db, a["rows"][0][2][0].s0_psnr_db - 10)

    def test_a_model_against_itself_changes_nothing_through_the_command(self):
        out = self.dir / "self.md"
        r = subprocess.run([PY, "-m", "training", "lcd-evaluate", str(self.pairs), "--model",
                            "before=%s" % DEFAULT_MODEL, "--model", "same=%s" % DEFAULT_MODEL, "--no-classical",
                            "--output", str(out)], cwd=REPO, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        text = out.read_text()
        self.assertEqual(r.stdout.strip(), text.strip())
        self.assertIn("| same | +0.000 | +0.000 | +0.0% |", text)
        self.assertIn("## Change against before", text)
        # progress: one line per frame on stderr
        self.assertEqual(sum(1 for line in r.stderr.splitlines() if line.startswith("frame ")), 3)
        self.assertIn("frame 3/3 frame0002", r.stderr)

    def test_errors_name_the_file(self):
        cases = [
            (["--model", "a=%s" % (self.dir / "missing.pfadn")], "a=%s: no such file" % (self.dir / "missing.pfadn")),
            (["--model", "a=%s" % DEFAULT_MODEL, "--baseline", "b"], "--baseline b is not one of"),
            (["--model", "a=%s" % DEFAULT_MODEL, "--model", "a=%s" % self.random], "names must differ"),
        ]
        bad_model = self.dir / "bad.pfadn"
        bad_model.write_bytes(b"not a model")
        cases.append((["--model", "x=%s" % bad_model], "x=%s: not a readable polard model file" % bad_model))
        for extra, expected in cases:
            with self.subTest(expected=expected):
                r = subprocess.run([PY, "-m", "training", "lcd-evaluate", str(self.pairs), "--no-classical"] + extra,
                                   cwd=REPO, capture_output=True, text=True)
                self.assertNotEqual(r.returncode, 0)
                self.assertIn(expected, r.stderr)
        broken = self.dir / "broken"
        if broken.exists():
            shutil.rmtree(broken)
        shutil.copytree(self.pairs, broken)
        mask_path = broken / "frame0001" / "mask.png"
        mask = cv2.imread(str(mask_path), cv2.IMREAD_UNCHANGED)
        mask[30, 50] = 7
        cv2.imwrite(str(mask_path), mask)
        r = subprocess.run([PY, "-m", "training", "lcd-evaluate", str(broken), "--no-classical", "--model",
                            "a=%s" % DEFAULT_MODEL], cwd=REPO, capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("%s has the value 7 at pixel (x 50, y 30)" % mask_path, r.stderr)
        empty = self.dir / "empty"
        empty.mkdir(exist_ok=True)
        r = subprocess.run([PY, "-m", "training", "lcd-evaluate", str(empty), "--model", "a=%s" % DEFAULT_MODEL],
                           cwd=REPO, capture_output=True, text=True)
        self.assertIn("%s holds no frame directories with truth_s0.tiff" % empty, r.stderr)
        (empty / "held-out").mkdir()
        r = subprocess.run([PY, "-m", "training", "lcd-evaluate", str(empty), "--model", "a=%s" % DEFAULT_MODEL],
                           cwd=REPO, capture_output=True, text=True)
        self.assertIn("evaluate on %s, the held-out poses" % (empty / "held-out"), r.stderr)


if __name__ == "__main__":
    unittest.main()
