"""Recorded frames from outside (training/recorded.py): the pixel cap from the header, regular
files only, meta.json checked; a good frame still loads. Recordings (REC.h5, read through
polard.recording) with their truth planes: codes, phases and truth as the directory layout
gives them, a short fine-tuning run on one, and files without the truth or not recordings."""
import json
import os
import struct
import tempfile
import time
import unittest
import zlib
from pathlib import Path

import cv2
import numpy as np

from training import recorded, synthetic
from training.image_header import DEFAULT_MAX_PIXELS, ImageHeaderError, check_image_file

REPO = Path(__file__).resolve().parents[2]
LAYOUT = REPO / "client" / "python" / "tests"  # recording_layout.py: h5py files in polard's layout


def png_declaring(width, height):
    """A tiny PNG whose IHDR declares width x height (8-bit grey) and holds one empty IDAT."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(b"\x00" * 1024)) + chunk(b"IEND", b""))


def tiff_with_two_widths():
    """A little-endian TIFF whose first IFD gives ImageWidth twice (1 and 100000)."""
    entries = [(256, 4, 1, 1), (256, 4, 1, 100000), (257, 4, 1, 1), (258, 3, 1, 8)]
    ifd = struct.pack("<H", len(entries)) + b"".join(struct.pack("<HHII", *e) for e in entries) + b"\0\0\0\0"
    return b"II*\x00" + struct.pack("<I", 8) + ifd + b"\0"


def tiff_with_huge_tiles():
    """An 8x8 TIFF declaring 27168x27168 tiles (OpenCV allocated 2.95 GB for it)."""
    entries = [(256, 3, 1, 8), (257, 3, 1, 8), (258, 3, 1, 8), (322, 4, 1, 27168), (323, 4, 1, 27168)]
    ifd = struct.pack("<H", len(entries)) + b"".join(struct.pack("<HHII", *e) for e in entries) + b"\0\0\0\0"
    return b"II*\x00" + struct.pack("<I", 8) + ifd + b"\0"


class RecordedFramesFromOutside(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.frame = Path(self.tmp.name) / "frame0"
        self.frame.mkdir()
        truth = np.zeros((4, 4), np.float32)
        for name in ("truth_s0.tiff", "truth_aolp.tiff"):
            cv2.imwrite(str(self.frame / name), truth)

    def tearDown(self):
        self.tmp.cleanup()

    def test_a_good_frame_loads(self):
        cv2.imwrite(str(self.frame / "mosaic.png"), np.full((4, 4), 4095, np.uint16))
        (self.frame / "meta.json").write_text(json.dumps({"bits": 12, "phase": "0,0"}))
        m, s0, aolp, dolp = recorded.RecordedFrame(self.frame).load()
        self.assertEqual(m.shape, (4, 4))
        self.assertAlmostEqual(float(m.max()), 1.0)

    def test_a_small_png_declaring_a_huge_image_is_refused_before_decoding(self):
        path = self.frame / "mosaic.png"
        path.write_bytes(png_declaring(20000, 20000))
        start = time.monotonic()
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(self.frame).load()
        self.assertLess(time.monotonic() - start, 5.0)
        self.assertIn(str(path), str(e.exception))
        self.assertIn("20000x20000", str(e.exception))
        self.assertIn("cap of %d pixels" % DEFAULT_MAX_PIXELS, str(e.exception))

    def test_a_tiff_giving_its_width_twice_is_refused(self):
        path = self.frame / "mosaic.tiff"
        path.write_bytes(tiff_with_two_widths())
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(self.frame).load()
        self.assertIn("ImageWidth twice", str(e.exception))

    def test_a_tiff_with_tiles_larger_than_the_image_is_refused(self):
        path = self.frame / "mosaic.tiff"
        path.write_bytes(tiff_with_huge_tiles())
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(self.frame).load()
        self.assertIn("tiles are 27168x27168 for a 8x8 image", str(e.exception))

    def test_a_fifo_is_refused_without_blocking(self):
        path = self.frame / "mosaic.png"
        os.mkfifo(path)
        with self.assertRaises(ImageHeaderError) as e:
            check_image_file(path, what="mosaic")
        self.assertIn("not a regular file", str(e.exception))

    def test_meta_json_is_checked(self):
        cv2.imwrite(str(self.frame / "mosaic.png"), np.zeros((4, 4), np.uint16))
        meta = self.frame / "meta.json"
        for text, expected in (('{"bits": "12"}', '"bits" is'), ('{"bits": 17}', "1..16"), ("[1]", "not a JSON object"),
                               ("{", str(meta)), ('{"phase": "a,b"}', "dx, dy 0 or 1"),
                               (" " * (recorded.MAX_META_BYTES + 1), "more than the limit")):
            with self.subTest(text=text[:20]):
                meta.write_text(text)
                with self.assertRaises(recorded.RecordedDataError) as e:
                    recorded.RecordedFrame(self.frame)
                self.assertIn(expected, str(e.exception))


class Masks(unittest.TestCase):
    """mask.png (255 = ground truth, 0 = none): checked, and crops are drawn where it is valid."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = Path(self.tmp.name)
        self.h, self.w = 64, 80

    def tearDown(self):
        self.tmp.cleanup()

    def frame(self, name="f0", mask=None, phase=(0, 0)):
        d = self.root / name
        d.mkdir()
        rng = np.random.default_rng(len(name))
        s0 = rng.uniform(0.2, 1.8, (self.h, self.w)).astype(np.float32)
        aolp = rng.uniform(-1.5, 1.5, (self.h, self.w)).astype(np.float32)
        dolp = np.full((self.h, self.w), 0.5, np.float32)
        cv2.imwrite(str(d / "mosaic.tiff"), synthetic.mosaic_from_stokes(s0, aolp, dolp, phase))
        for k, v in (("s0", s0), ("aolp", aolp), ("dolp", dolp)):
            cv2.imwrite(str(d / ("truth_%s.tiff" % k)), v)
        (d / "meta.json").write_text(json.dumps({"phase": "%d,%d" % phase}))
        if mask is not None:
            cv2.imwrite(str(d / "mask.png"), mask)
        return d

    def test_mask_is_read_and_checked(self):
        mask = np.zeros((self.h, self.w), np.uint8)
        mask[10:50, 30:70] = 255
        d = self.frame(mask=mask)
        planes, got = recorded.RecordedFrame(d).load_with_mask()
        np.testing.assert_array_equal(got, mask == 255)
        self.assertEqual(len(recorded.RecordedFrame(d).load()), 4)
        bad = mask.copy()
        bad[12, 40] = 128
        cv2.imwrite(str(d / "mask.png"), bad)
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(d).load_with_mask()
        self.assertIn(str(d / "mask.png"), str(e.exception))
        self.assertIn("value 128 at pixel (x 40, y 12)", str(e.exception))
        self.assertIn("255 = ground truth, 0 = none", str(e.exception))
        cv2.imwrite(str(d / "mask.png"), mask[:, :40])
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(d).load_with_mask()
        self.assertIn("mask.png is 40x64, the mosaic is 80x64", str(e.exception))
        cv2.imwrite(str(d / "mask.png"), mask.astype(np.uint16) * 257)
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedFrame(d).load_with_mask()
        self.assertIn("not an 8-bit single-channel image", str(e.exception))

    def test_crops_of_a_masked_frame_hold_valid_pixels(self):
        mask = np.zeros((self.h, self.w), np.uint8)
        mask[:, 50:] = 255  # 30 valid columns of 80
        self.frame(mask=mask, phase=(1, 0))
        ds = recorded.RecordedDataset(self.root, split="all")
        rng = np.random.default_rng(0)
        seen = set()
        for _ in range(20):
            b = ds.batch(rng, 4, 32, (0, 0))
            self.assertEqual(b["mask"].shape, (4, 1, 32, 32))
            for k in range(4):
                self.assertGreaterEqual(b["mask"][k].sum(), 0.5 * 32 * 32)
                seen.add(float(b["mask"][k].sum()))
        self.assertGreater(len(seen), 1)  # not one fixed crop
        # a small valid region: every crop holds at least half of what the best crop holds
        mask[:] = 0
        mask[20:30, 60:72] = 255
        cv2.imwrite(str(self.root / "f0" / "mask.png"), mask)
        ds = recorded.RecordedDataset(self.root, split="all")
        for _ in range(10):
            b = ds.batch(rng, 4, 32, (0, 0))
            for k in range(4):
                self.assertGreaterEqual(b["mask"][k].sum(), 60)
        mask[:] = 0
        cv2.imwrite(str(self.root / "f0" / "mask.png"), mask)
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedDataset(self.root, split="all").batch(rng, 4, 32, (0, 0))
        self.assertIn("no valid pixel in any 32x32 crop", str(e.exception))
        self.assertIn(str(self.root / "f0"), str(e.exception))

    def test_crops_keep_the_masks_alignment_with_the_truth(self):
        mask = np.zeros((self.h, self.w), np.uint8)
        mask[8:56, 16:64] = 255
        d = self.frame(mask=mask, phase=(1, 1))
        ds = recorded.RecordedDataset(self.root, split="all")
        (m, s0, aolp, dolp), full = recorded.RecordedFrame(d).load_with_mask()
        rng = np.random.default_rng(1)
        for _ in range(8):
            b = ds.batch(rng, 2, 16, (0, 0))
            for k in range(2):
                ys, xs = np.nonzero((s0 == b["s0"][k, 0, 0, 0]))
                y0, x0 = int(ys[0]), int(xs[0])
                np.testing.assert_array_equal(b["s0"][k, 0], s0[y0:y0 + 16, x0:x0 + 16])
                np.testing.assert_array_equal(b["mask"][k, 0], full[y0:y0 + 16, x0:x0 + 16])
                self.assertEqual((x0 % 2, y0 % 2), (1, 1))  # the crop puts the frame into the model's phase

    def test_a_frame_without_a_mask_is_cropped_as_before(self):
        self.frame()
        ds = recorded.RecordedDataset(self.root, split="all")
        b = ds.batch(np.random.default_rng(4), 3, 16, (0, 0))
        self.assertNotIn("mask", b)
        self.assertIsNone(ds.mask(0))
        # the draws of the unmasked path: frame index, then (x, y) per crop
        rng = np.random.default_rng(4)
        rng.integers(1)
        _, (m, s0, _, _) = ds.frame(0)
        for k in range(3):
            x0 = 2 * int(rng.integers(0, (self.w - 16) // 2 + 1))
            y0 = 2 * int(rng.integers(0, (self.h - 16) // 2 + 1))
            np.testing.assert_array_equal(b["s0"][k, 0], s0[y0:y0 + 16, x0:x0 + 16])

    def test_whole_frames_carry_the_mask(self):
        mask = np.full((self.h, self.w), 255, np.uint8)
        mask[:, :8] = 0
        self.frame("a", mask=mask, phase=(1, 0))
        self.frame("b")
        rows = recorded.RecordedDataset(self.root, split="all").whole_frames((0, 0), with_mask=True)
        self.assertEqual([r[0] for r in rows], ["a", "b"])
        self.assertEqual(rows[0][5].shape, rows[0][1].shape)
        np.testing.assert_array_equal(rows[0][5], (mask == 255)[:, 1:1 + 78])
        self.assertIsNone(rows[1][5])
        self.assertEqual(len(recorded.RecordedDataset(self.root, split="all").whole_frames((0, 0))[0]), 5)


def h5py_missing():
    try:
        import h5py  # noqa: F401
    except ImportError:
        return True
    return False


@unittest.skipIf(h5py_missing(), "h5py not importable (Debian: python3-h5py)")
class Recordings(unittest.TestCase):
    """REC.h5 with /planes/truth_*: frames in three phases, 12-bit codes."""
    PHASES = ((1, 0), (0, 1), (1, 1))

    def setUp(self):
        import sys
        sys.path.insert(0, str(LAYOUT))
        import recording_layout
        self.layout = recording_layout
        self.tmp = tempfile.TemporaryDirectory()
        self.path = Path(self.tmp.name) / "REC.h5"

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, planes=("truth_s0", "truth_aolp", "truth_dolp"), height=20, width=24):
        w = self.layout.LayoutWriter(str(self.path), width=width, height=height, bits=12, planes=planes)
        f = lambda v: np.full((height, width), v, np.float32)
        truth = {"truth_s0": f(1.2), "truth_aolp": f(0.4), "truth_dolp": f(0.7)}
        for i, phase in enumerate(self.PHASES):
            m = synthetic.mosaic_from_stokes(truth["truth_s0"], truth["truth_aolp"], truth["truth_dolp"], phase)
            codes = np.rint(np.clip(m, 0, 1) * 4095).astype(np.uint16)
            w.append(codes, self.layout.frame_row(i, phase), {k: truth[k] for k in planes})
        w.close()
        return truth

    def test_frames_codes_phases_and_truth(self):
        self.write()
        ds = recorded.RecordedDataset(self.path, split="all")
        self.assertEqual([f.name for f in ds.frames], ["REC#000000", "REC#000001", "REC#000002"])
        self.assertEqual([f.phase for f in ds.frames], list(self.PHASES))
        self.assertEqual({f.bits for f in ds.frames}, {12})
        f, (m, s0, aolp, dolp) = ds.frame(1)
        self.assertEqual((m.dtype, m.shape), (np.float32, (20, 24)))
        self.assertLessEqual(float(m.max()), 1.0)
        np.testing.assert_array_equal(s0, np.full((20, 24), 1.2, np.float32))
        np.testing.assert_array_equal(dolp, np.full((20, 24), 0.7, np.float32))
        # Crops land in the model's phase whatever each frame's (as for frame directories).
        expected = synthetic.mosaic_from_stokes(np.full((8, 8), 1.2, np.float32), np.full((8, 8), 0.4, np.float32),
                                                np.full((8, 8), 0.7, np.float32), (0, 0))
        rng = np.random.default_rng(0)
        for _ in range(6):
            b = ds.batch(rng, 2, 8, (0, 0))
            np.testing.assert_allclose(b["mosaic"][0, 0], expected, atol=0.5 / 4095 + 1e-6)
        self.assertIn("recording %s (3 frames)" % self.path, recorded.describe(self.path))
        train, val = (recorded.RecordedDataset(self.path, split=k) for k in ("train", "val"))
        self.assertEqual(len(train) + len(val), 3)
        self.assertTrue(train.frames and val.frames)

    def test_without_truth_dolp_the_angle_is_trained_everywhere(self):
        self.write(planes=("truth_s0", "truth_aolp"))
        _, (_, _, _, dolp) = recorded.RecordedDataset(self.path, split="all").frame(0)
        np.testing.assert_array_equal(dolp, np.ones((20, 24), np.float32))

    def test_a_recording_without_the_truth_is_refused_with_how_to_add_it(self):
        self.write(planes=("truth_s0",))
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedDataset(self.path)
        self.assertIn("has no truth_aolp plane (its planes: truth_s0)", str(e.exception))
        self.assertIn("docs/training.md", str(e.exception))

    def test_a_truth_mask_plane_is_the_frames_mask(self):
        w = self.layout.LayoutWriter(str(self.path), width=24, height=20, bits=12,
                                     planes=("truth_s0", "truth_aolp", "truth_mask"))
        f = lambda v: np.full((20, 24), v, np.float32)
        mask = f(0.0)
        mask[4:16, 6:20] = 1.0
        for i in range(2):
            bad = mask.copy()
            if i == 1:
                bad[5, 7] = 0.5
            m = synthetic.mosaic_from_stokes(f(1.0), f(0.2), f(0.6), (0, 0))
            w.append(np.rint(m * 4095).astype(np.uint16), self.layout.frame_row(i),
                     {"truth_s0": f(1.0), "truth_aolp": f(0.2), "truth_mask": bad})
        w.close()
        ds = recorded.RecordedDataset(self.path, split="all")
        np.testing.assert_array_equal(ds.mask(0), mask == 1.0)
        good = recorded.RecordedDataset(self.path, split="all")
        good.frames = good.frames[:1]  # frame 0 only: its crops carry the mask
        b = good.batch(np.random.default_rng(0), 2, 8, (0, 0))
        self.assertEqual(b["mask"].shape, (2, 1, 8, 8))
        self.assertTrue((b["mask"].reshape(2, -1).sum(1) >= 32).all())
        with self.assertRaises(recorded.RecordedDataError) as e:
            ds.mask(1)
        self.assertIn("%s frame 1 plane truth_mask has the value 0.5 at pixel (x 7, y 5)" % self.path, str(e.exception))
        self.assertIn("1 = ground truth, 0 = none", str(e.exception))

    def test_not_a_recording(self):
        self.path.write_text("not hdf5")
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedDataset(self.path)
        self.assertIn("cannot open as HDF5", str(e.exception))
        with self.assertRaises(recorded.RecordedDataError) as e:
            recorded.RecordedDataset(Path(self.tmp.name) / "missing.h5")
        self.assertIn("neither a directory of frames nor a recording", str(e.exception))

    def test_a_short_finetune_on_a_recording(self):
        import torch
        from training import model_file, pfadn_torch, trainer
        torch.set_num_threads(1)
        self.write(height=64, width=80)
        init = model_file.ModelFile(name="init", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(2)),
                                    provenance=model_file.Provenance(source="unit-test weights"))
        model_file.save_model_file(init, Path(self.tmp.name) / "init.pfadn")
        r = trainer.Recipe(steps=2, batch=2, tile=32, checkpoint_every=2, validate_every=2, log_every=1, photos=False,
                           seed=3, init=str(Path(self.tmp.name) / "init.pfadn"), recorded=str(self.path), lr=1e-4)
        result = trainer.train(Path(self.tmp.name) / "ft", r, quiet=True)
        self.assertTrue(result["validation"])
        m = model_file.load_model_file(Path(self.tmp.name) / "ft" / "model.pfadn")
        self.assertIn("recording %s" % self.path, m.provenance.training_data)


if __name__ == "__main__":
    unittest.main()
