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
