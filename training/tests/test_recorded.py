"""Recorded frames from outside (training/recorded.py): the pixel cap from the header, regular
files only, meta.json checked; a good frame still loads."""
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

from training import recorded
from training.image_header import DEFAULT_MAX_PIXELS, ImageHeaderError, check_image_file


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


if __name__ == "__main__":
    unittest.main()
