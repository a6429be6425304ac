"""Training, resuming, fine-tuning and export, on tiny procedural runs (seconds)."""
import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np
import torch

from training import loss, model_file, pfadn_torch, recorded, synthetic, trainer

torch.set_num_threads(1)
REPO = Path(__file__).resolve().parents[2]


def tiny_recipe(**kw):
    base = dict(steps=4, batch=2, tile=32, checkpoint_every=2, validate_every=0, log_every=1, photos=False, seed=3)
    base.update(kw)
    return trainer.Recipe(**base)


class Schedule(unittest.TestCase):
    def test_lr_constant_then_geometric_to_final(self):
        r = trainer.Recipe(steps=300, lr=1e-3, lr_final=1e-4, decay_fraction=1 / 3)
        self.assertEqual(trainer.learning_rate(r, 0), 1e-3)
        self.assertEqual(trainer.learning_rate(r, 199), 1e-3)
        self.assertAlmostEqual(trainer.learning_rate(r, 299), 1e-4, places=12)
        mid = trainer.learning_rate(r, 200 + 99 // 2)
        self.assertTrue(1e-4 < mid < 1e-3)
        lrs = [trainer.learning_rate(r, s) for s in range(200, 300)]
        self.assertTrue(all(a >= b for a, b in zip(lrs, lrs[1:])))


class Learning(unittest.TestCase):
    def test_loss_falls_when_overfitting_a_batch(self):
        torch.manual_seed(0)
        net = pfadn_torch.PFADN()
        opt = torch.optim.Adam(net.parameters(), lr=2e-3)
        b = synthetic.make_batch("train", 0, 0, 2, (32, 32), photos=[])
        meta = model_file.ModelFile()
        x = torch.from_numpy(b["mosaic"])
        ti, tuv = loss.targets(meta, torch.from_numpy(b["s0"]), torch.from_numpy(b["aolp"]))
        dolp = torch.from_numpy(b["dolp"])
        first = None
        for _ in range(100):
            i, uv = net(x)
            total, _, _ = loss.pfadn_loss(i, uv, ti, tuv, dolp)
            first = float(total) if first is None else first
            opt.zero_grad()
            total.backward()
            opt.step()
        self.assertLess(float(total), 0.6 * first)


class Runs(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_resume_equals_an_uninterrupted_run(self):
        trainer.train(self.dir / "a", tiny_recipe(steps=4), quiet=True)
        trainer.train(self.dir / "b", tiny_recipe(steps=4), quiet=True, max_minutes=0)  # stops after step 1
        ck = trainer.load_checkpoint(self.dir / "b" / "checkpoint.pt")
        self.assertEqual(ck["step"], 1)
        result = trainer.train(self.dir / "b", None, resume=True, quiet=True)
        self.assertEqual(result["step"], 4)
        a = trainer.load_checkpoint(self.dir / "a" / "checkpoint.pt")["network"]
        b = trainer.load_checkpoint(self.dir / "b" / "checkpoint.pt")["network"]
        for k in a:
            self.assertTrue(torch.allclose(a[k], b[k], atol=1e-6), k)
        with self.assertRaises(FileExistsError):
            trainer.train(self.dir / "a", tiny_recipe(), quiet=True)

    def test_resume_can_extend_the_run_and_change_threads_and_final_lr(self):
        trainer.train(self.dir / "c", tiny_recipe(steps=6, decay_fraction=0.5), quiet=True, max_minutes=0)
        r = trainer.Recipe(**trainer.load_checkpoint(self.dir / "c" / "checkpoint.pt")["recipe"])
        r.steps, r.threads, r.lr_final = 8, 2, 1e-6
        result = trainer.train(self.dir / "c", r, resume=True, quiet=True)
        self.assertEqual(result["step"], 8)
        kept = trainer.load_checkpoint(self.dir / "c" / "checkpoint.pt")["recipe"]
        self.assertEqual((kept["steps"], kept["threads"], kept["lr_final"]), (8, 2, 1e-6))
        logged = [json.loads(line) for line in (self.dir / "c" / "log.jsonl").read_text().splitlines()]
        lrs = {e["step"]: e["lr"] for e in logged if "lr" in e}
        self.assertAlmostEqual(lrs[8], 1e-6)  # the last step runs at the new final lr
        for step, lr in lrs.items():
            if step > 1:
                self.assertAlmostEqual(lr, trainer.learning_rate(r, step - 1), msg=step)

    def test_angle_loss_floor_is_kept_changed_on_resume_and_recorded(self):
        trainer.train(self.dir / "f", tiny_recipe(steps=4), quiet=True, max_minutes=0)
        ck_path = self.dir / "f" / "checkpoint.pt"
        self.assertEqual(trainer.load_checkpoint(ck_path)["recipe"]["dolp_floor"], loss.DOLP_FLOOR)
        # a checkpoint written before the floor was a setting resumes with the floor it was trained with
        ck = torch.load(str(ck_path))
        del ck["recipe"]["dolp_floor"]
        torch.save(ck, str(ck_path))
        self.assertEqual(trainer.load_checkpoint(ck_path)["recipe"]["dolp_floor"], loss.LEGACY_DOLP_FLOOR)
        cmd = [sys.executable, "-m", "training", "resume", str(self.dir / "f")]
        bad = subprocess.run(cmd + ["--dolp-floor", "1.5"], cwd=REPO, capture_output=True, text=True)
        self.assertNotEqual(bad.returncode, 0)
        self.assertIn("--dolp-floor: '1.5': expected a DoLP in [0, 1)", bad.stderr)
        subprocess.run(cmd + ["--dolp-floor", "0.2"], cwd=REPO, check=True, capture_output=True)
        self.assertEqual(trainer.load_checkpoint(ck_path)["recipe"]["dolp_floor"], 0.2)
        notes = model_file.load_model_file(self.dir / "f" / "model.pfadn").provenance.notes
        self.assertIn("doubled-angle vector where DoLP >= 0.2", notes)

    def test_train_only_angle_keeps_every_other_weight_and_so_s0(self):
        init = model_file.ModelFile(name="init", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(5)),
                                    provenance=model_file.Provenance(source="unit-test weights"))
        model_file.save_model_file(init, self.dir / "init.pfadn")
        trainer.train(self.dir / "ang", tiny_recipe(steps=3, init=str(self.dir / "init.pfadn"), train_only="angle",
                                                    lr=1e-2), quiet=True)
        net0 = pfadn_torch.load_weights(pfadn_torch.PFADN(), init)
        net = pfadn_torch.PFADN()
        ck = trainer.load_checkpoint(self.dir / "ang" / "checkpoint.pt")
        net.load_state_dict(ck["network"])
        changed = {k for k, v in net.state_dict().items() if not torch.equal(v, net0.state_dict()[k])}
        self.assertTrue(changed)
        self.assertTrue(all(k.startswith(("ang_", "head_")) for k in changed), changed)
        x = torch.from_numpy(synthetic.make_batch("held_out", 1, 0, 1, (32, 32), photos=[])["mosaic"])
        with torch.no_grad():
            (i0, uv0), (i1, uv1) = net0(x), net(x)
        self.assertTrue(torch.equal(i0, i1))
        self.assertFalse(torch.equal(uv0, uv1))
        self.assertIn("only the angle branch trained", model_file.load_model_file(self.dir / "ang" / "model.pfadn")
                      .provenance.notes)
        # resuming keeps it
        trainer.train(self.dir / "ang", trainer.Recipe(**dict(ck["recipe"], steps=4)), resume=True, quiet=True)
        net.load_state_dict(trainer.load_checkpoint(self.dir / "ang" / "checkpoint.pt")["network"])
        with torch.no_grad():
            self.assertTrue(torch.equal(net(x)[0], i0))
        with self.assertRaises(ValueError) as e:
            trainer.train(self.dir / "bad", tiny_recipe(train_only="intensity"), quiet=True)
        self.assertIn("train_only 'intensity'; accepted: '', 'angle'", str(e.exception))

    def test_export_carries_provenance_and_conventions(self):
        trainer.train(self.dir / "run", tiny_recipe(steps=2, validate_every=2, validation_tiles=1), quiet=True)
        m = model_file.load_model_file(self.dir / "run" / "model.pfadn")
        self.assertEqual((m.aolp_sign, m.intensity_meaning, m.input_scale, m.mosaic_phase), (1, "s0", 1.0, (0, 0)))
        self.assertEqual(m.provenance.date, model_file.today())
        self.assertIn("random initialisation", m.provenance.source)
        self.assertIn("synthetic", m.provenance.training_data)
        self.assertIn("2 of 2 steps", m.provenance.notes)
        self.assertIn("validation", m.provenance.notes)
        self.assertIn("PyTorch", m.provenance.tool)
        log = [json.loads(l) for l in (self.dir / "run" / "log.jsonl").read_text().splitlines()]
        self.assertTrue(any("val_s0_psnr_db" in l for l in log))
        # the exported weights are the checkpoint's
        net = pfadn_torch.PFADN()
        net.load_state_dict(trainer.load_checkpoint(self.dir / "run" / "checkpoint.pt")["network"])
        exported = pfadn_torch.export_tensors(net)
        for k, v in exported.items():
            np.testing.assert_array_equal(m.tensors[k], v)

    def test_finetune_on_recorded_frames_keeps_the_models_conventions(self):
        data = self.dir / "recorded"
        # frames recorded in another phase than the model's, 12-bit PNG
        subprocess.run([sys.executable, "-m", "training", "make-recorded", str(data), "--count", "3", "--width", "80",
                        "--height", "64", "--phase-dx", "1", "--no-photos"],
                       check=True, cwd=REPO, capture_output=True)
        init = model_file.ModelFile(name="init", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(2)),
                                    aolp_sign=-1, intensity_meaning="half_s0",
                                    provenance=model_file.Provenance(source="unit-test weights"))
        model_file.save_model_file(init, self.dir / "init.pfadn")
        r = tiny_recipe(steps=3, init=str(self.dir / "init.pfadn"), recorded=str(data), camera_serial="SN-0042",
                        validate_every=3, lr=1e-4)
        result = trainer.train(self.dir / "ft", r, quiet=True)
        self.assertTrue(result["validation"])
        m = model_file.load_model_file(self.dir / "ft" / "model.pfadn")
        self.assertEqual((m.aolp_sign, m.intensity_meaning), (-1, "half_s0"))
        self.assertEqual(m.provenance.camera_serial, "SN-0042")
        self.assertIn("init.pfadn", m.provenance.source)
        self.assertIn("recorded frames", m.provenance.training_data)
        self.assertFalse(np.array_equal(m.tensors["int.map1.kernel"], init.tensors["int.map1.kernel"]))

    def test_synthetic_mix_fills_part_of_each_recorded_batch(self):
        from unittest import mock
        data = self.dir / "recorded-mix"
        subprocess.run([sys.executable, "-m", "training", "make-recorded", str(data), "--count", "2", "--width", "80",
                        "--height", "64", "--no-photos"], check=True, cwd=REPO, capture_output=True)
        init = model_file.ModelFile(name="init", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(4)),
                                    provenance=model_file.Provenance(source="unit-test weights"))
        model_file.save_model_file(init, self.dir / "init-mix.pfadn")
        seen = []
        real_loss = loss.pfadn_loss

        def spy_loss(intensity, *args, **kw):
            seen.append(intensity.shape[0])
            return real_loss(intensity, *args, **kw)
        with mock.patch.object(trainer.synthetic, "make_batch", wraps=synthetic.make_batch) as mb, \
                mock.patch.object(trainer.RecordedDataset, "batch", autospec=True,
                                  side_effect=recorded.RecordedDataset.batch) as rb, \
                mock.patch.object(trainer.loss_mod, "pfadn_loss", side_effect=spy_loss):
            trainer.train(self.dir / "mix", tiny_recipe(steps=2, batch=4, init=str(self.dir / "init-mix.pfadn"),
                                                        recorded=str(data), synthetic_mix=0.5), quiet=True)
        self.assertEqual([c.args[3] for c in mb.call_args_list], [2, 2])  # count 2 of each batch of 4
        self.assertEqual([c.args[2] for c in mb.call_args_list], [0, 2])  # fresh samples every step
        self.assertEqual([c.args[2] for c in rb.call_args_list], [2, 2])
        self.assertEqual(seen, [4, 4])
        m = model_file.load_model_file(self.dir / "mix" / "model.pfadn")
        self.assertIn("synthetic mix 0.5", m.provenance.notes)
        self.assertIn("mixed with synthetic data", m.provenance.training_data)
        self.assertIn("2 of each batch of 4", m.provenance.training_data)
        # a recorded mask is kept; the synthetic samples train everywhere
        rec = {k: np.zeros((1, 1, 4, 4), np.float32) for k in ("mosaic", "s0", "aolp", "dolp", "mask")}
        syn = {k: np.full((2, 1, 4, 4), 0.5, np.float32) for k in ("mosaic", "s0", "aolp", "dolp")}
        b = trainer._mixed(rec, syn)
        self.assertEqual(b["mask"].shape, (3, 1, 4, 4))
        self.assertEqual(float(b["mask"][0].max()), 0.0)
        self.assertEqual(float(b["mask"][1:].min()), 1.0)
        self.assertNotIn("mask", trainer._mixed({k: v for k, v in rec.items() if k != "mask"}, syn))
        for bad in (1.0, -0.1, 0.9):  # 0.9 of 4 rounds to 4: no recorded sample left
            with self.assertRaises(ValueError):
                trainer.train(self.dir / ("bad%g" % bad), tiny_recipe(batch=4, recorded=str(data), synthetic_mix=bad,
                                                                      init=str(self.dir / "init-mix.pfadn")),
                              quiet=True)

    def test_recorded_crops_are_in_the_models_phase(self):
        data = self.dir / "rec"
        for phase in ((1, 0), (0, 1), (1, 1)):
            d = data / ("p%d%d" % phase)
            d.mkdir(parents=True)
            f = lambda v: np.full((20, 24), v, np.float32)
            s0, aolp, dolp = f(1.2), f(0.4), f(0.7)
            m = synthetic.mosaic_from_stokes(s0, aolp, dolp, phase)
            import cv2
            cv2.imwrite(str(d / "mosaic.tiff"), m)
            for k, v in (("s0", s0), ("aolp", aolp), ("dolp", dolp)):
                cv2.imwrite(str(d / ("truth_%s.tiff" % k)), v)
            (d / "meta.json").write_text(json.dumps({"phase": "%d,%d" % phase}))
        ds = recorded.RecordedDataset(data, split="all")
        rng = np.random.default_rng(0)
        expected = synthetic.mosaic_from_stokes(np.full((8, 8), 1.2, np.float32), np.full((8, 8), 0.4, np.float32),
                                                np.full((8, 8), 0.7, np.float32), (0, 0))
        for _ in range(6):
            b = ds.batch(rng, 2, 8, (0, 0))
            np.testing.assert_allclose(b["mosaic"][0, 0], expected, atol=1e-6)
        self.assertEqual(recorded.parse_phase("90-45/135-0"), (0, 0))
        self.assertEqual(recorded.parse_phase("45-90/0-135"), (1, 0))
        with self.assertRaises(recorded.RecordedDataError):
            recorded.parse_phase("0-45/90-135")


class Cli(unittest.TestCase):
    def test_random_model_and_info(self):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "r.pfadn"
            subprocess.run([sys.executable, "-m", "training", "random-model", "-o", str(out), "--seed", "4"],
                           check=True, cwd=REPO, capture_output=True)
            info = subprocess.run([sys.executable, "-m", "training", "info", str(out)], check=True, cwd=REPO,
                                  capture_output=True, text=True).stdout
            self.assertIn("pfadn-random-4", info)
            self.assertIn("16287 parameters", info)


class Acceptance(unittest.TestCase):
    def test_finetune_train_only_and_synthetic_mix_flags(self):
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            subprocess.run([sys.executable, "-m", "training", "make-recorded", str(d / "rec"), "--count", "2",
                            "--width", "80", "--height", "64", "--no-photos"], check=True, cwd=REPO, capture_output=True)
            subprocess.run([sys.executable, "-m", "training", "random-model", "-o", str(d / "init.pfadn"), "--seed", "4"],
                           check=True, cwd=REPO, capture_output=True)
            base = [sys.executable, "-m", "training", "finetune", "--init", str(d / "init.pfadn"), "--steps", "1",
                    "--batch", "2", "--tile", "32", "--validate-every", "0", "--no-photos"]
            subprocess.run(base + [str(d / "ft"), "--recorded", str(d / "rec"), "--train-only", "angle",
                                   "--synthetic-mix", "0.5"], check=True, cwd=REPO, capture_output=True)
            recipe = json.loads((d / "ft" / "recipe.json").read_text())
            self.assertEqual((recipe["train_only"], recipe["synthetic_mix"]), ("angle", 0.5))
            for extra, message in ((["--recorded", str(d / "rec"), "--synthetic-mix", "1"], "expected a share in [0, 1)"),
                                   (["--synthetic-mix", "0.5"], "--synthetic-mix needs --recorded"),
                                   (["--train-only", "intensity"], "invalid choice: 'intensity'")):
                r = subprocess.run(base + [str(d / "bad")] + extra, cwd=REPO, capture_output=True, text=True)
                self.assertNotEqual(r.returncode, 0)
                self.assertIn(message, r.stderr)

    def test_issue_bar_for_the_default_model(self):
        from training import evaluate
        row = lambda psnr, aolp: {"s0_psnr_db": (psnr, 0), "aolp_mae_deg_masked": (aolp, 0)}
        default = evaluate.DEFAULT_MODEL_LABEL
        rows = [("Bilinear", row(30.0, 2.0)), ("Bicubic", row(31.0, 3.0)), (default, row(32.1, 1.1))]
        gain, ratio, ok = evaluate.acceptance(rows)
        self.assertAlmostEqual(gain, 1.1)
        self.assertAlmostEqual(ratio, 0.55)
        self.assertTrue(ok)
        rows[2] = (default, row(31.5, 1.1))
        self.assertFalse(evaluate.acceptance(rows)[2])
        rows[2] = (default, row(33.0, 1.3))
        self.assertFalse(evaluate.acceptance(rows)[2])
        self.assertIsNone(evaluate.acceptance(rows[:2]))

    def test_s0_gain_finds_a_models_intensity_scale(self):
        from training import metrics
        rng = np.random.default_rng(5)
        truth = rng.uniform(0.1, 1.8, (40, 40))
        self.assertAlmostEqual(metrics.s0_gain(truth, truth), 1.0)
        self.assertAlmostEqual(metrics.s0_gain(0.8 * truth, truth), 1.25)
        noisy = 0.8 * truth + rng.normal(0, 0.01, truth.shape)
        g = metrics.s0_gain(noisy, truth)
        self.assertAlmostEqual(g, 1.25, places=2)
        self.assertGreater(metrics.s0_psnr_db(g * noisy, truth), metrics.s0_psnr_db(noisy, truth) + 10)
        self.assertEqual(metrics.s0_psnr_db(truth, truth), float("inf"))


if __name__ == "__main__":
    unittest.main()
