#!/usr/bin/python3
"""polard.recording against files written with h5py in the layout of recording_file.h
(recording_layout.py): values and types of everything read, the complete frames of a writer
killed mid-frame and of one killed with SIGKILL, and files that are not recordings or are
hostile, each refused with the attribute or dataset named. A C++-written file (RecordingWriter,
via polarctl record) is read by test_package.py when the build has it.

Run by CTest (client/CMakeLists.txt, client.python_recording) as /usr/bin/python3; by hand:
/usr/bin/python3 client/python/tests/test_recording.py
Exit status 0 passed, 1 failed, 77 (CTest's skip code) when numpy or h5py is missing."""
import importlib.util
import os
import signal
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # polard from this checkout
sys.path.insert(0, str(HERE))         # recording_layout
SKIP = 77


def missing_prerequisites():
    for m in ("numpy", "h5py"):
        if importlib.util.find_spec(m) is None:
            return "Python module %r not importable by %s (Debian: python3-%s)" % (m, sys.executable, m)
    return None


class Files(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="polard-recording-test-")
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name="rec.h5"):
        return str(self.dir / name)


class Reading(Files):
    def test_frames_codes_metadata_and_attributes_round_trip(self):
        import numpy as np
        import recording_layout as layout
        from polard.recording import Recording
        w = layout.LayoutWriter(self.path(), width=10, height=4, bits=12)
        for i in range(3):
            w.append(layout.frame_codes(i, 4, 10, 12), layout.frame_row(i, phase=(1, 0), lost_before=2 * (i == 2)))
        w.add_loss(2, 2, 1)
        w.add_loss(2, 5, 2)
        w.close(complete=True)
        with Recording(self.path()) as rec:
            self.assertEqual((len(rec), rec.frames, rec.width, rec.height, rec.bits), (3, 3, 10, 4, 12))
            self.assertTrue(rec.complete)
            self.assertEqual(rec.frames_lost, 7)
            info = rec.info
            self.assertEqual((info["camera_serial"], info["pixel_format"], info["polard_format"]),
                             ("PY19", "Mono12p", "polard-recording"))
            self.assertIsInstance(info["config"], str)
            self.assertIs(type(info["pixel_bits"]), int)
            self.assertEqual(rec.planes, [])
            self.assertEqual(rec.losses, [{"after_sequence": 2, "count": 2, "cause": "writer_queue_full"},
                                          {"after_sequence": 2, "count": 5, "cause": "sequence_gap"}])
            codes, meta = rec.frame(1)
            self.assertEqual((codes.dtype, codes.shape), (np.dtype(np.uint16), (4, 10)))
            np.testing.assert_array_equal(codes, layout.frame_codes(1, 4, 10, 12))
            self.assertEqual(meta, {"index": 1, "frame_id": 1001, "sequence": 2, "session": 7,
                                    "timestamp_ns": 45_000_000, "host_timestamp_ns": 1_700_000_000_040_000_000,
                                    "exposure_us": 1001.0, "gain_db": 0.5, "phase_dx": 1, "phase_dy": 0,
                                    "lost_before": 0, "phase": (1, 0)})
            self.assertIs(type(meta["timestamp_ns"]), int)
            self.assertEqual(rec.metadata(-1)["lost_before"], 2)
            self.assertEqual(rec[-1][1], rec.metadata(2))
            np.testing.assert_array_equal(rec[0][0], layout.frame_codes(0, 4, 10, 12))
            self.assertEqual([m["sequence"] for _, m in rec], [1, 2, 3])
            for i, (c, _) in enumerate(rec):
                np.testing.assert_array_equal(c, layout.frame_codes(i, 4, 10, 12))
            np.testing.assert_allclose(rec.mosaic(0), layout.frame_codes(0, 4, 10, 12) / 4095.0, rtol=1e-6)
            self.assertEqual(list(rec.table()["frame_id"]), [1000, 1001, 1002])
            with self.assertRaisesRegex(IndexError, "frame 3: .* has 3 complete frame"):
                rec.frame(3)
            with self.assertRaises(TypeError):
                rec.frame(1.0)

    def test_planes(self):
        import numpy as np
        import recording_layout as layout
        from polard.recording import Recording
        layout.write_recording(self.path(), frames=2, planes=("s0", "aolp"))
        with Recording(self.path()) as rec:
            self.assertEqual(rec.planes, ["s0", "aolp"])  # the order of the attribute planes
            p = rec.plane(1, "aolp")
            self.assertEqual((p.dtype, p.shape), (np.dtype(np.float32), (6, 8)))
            np.testing.assert_allclose(p, layout.frame_codes(1, 6, 8, 12) / 1000 + 1, rtol=1e-6)
            with self.assertRaisesRegex(KeyError, "no plane 'dolp' .*s0, aolp"):
                rec.plane(0, "dolp")

    def test_the_validity_plane_is_uint8(self):
        import numpy as np
        import recording_layout as layout
        from polard.recording import Recording
        w = layout.LayoutWriter(self.path(), planes=("validity", "aolp_sigma"))
        for i in range(2):
            codes = layout.frame_codes(i, 6, 8, 12)
            w.append(codes, layout.frame_row(i), {"validity": (codes % 8).astype("uint8"),
                                                  "aolp_sigma": codes.astype("float32") / 4095})
        w.close()
        with Recording(self.path()) as rec:
            bits = rec.plane(1, "validity")
            self.assertEqual((bits.dtype, bits.shape), (np.dtype(np.uint8), (6, 8)))
            np.testing.assert_array_equal(bits, layout.frame_codes(1, 6, 8, 12) % 8)
            self.assertEqual(rec.plane(1, "aolp_sigma").dtype, np.dtype(np.float32))

    def test_planes_without_the_attribute_are_the_groups_datasets(self):
        import recording_layout as layout
        from polard.recording import Recording
        import h5py
        layout.write_recording(self.path(), frames=2, planes=("truth_s0", "truth_aolp"))
        with h5py.File(self.path(), "r+") as f:
            del f.attrs["planes"]
        with Recording(self.path()) as rec:
            self.assertEqual(rec.planes, ["truth_aolp", "truth_s0"])

    def test_a_writer_killed_between_mosaic_and_row_leaves_the_complete_frames(self):
        import recording_layout as layout
        from polard.recording import Recording
        w = layout.LayoutWriter(self.path(), planes=("s0",))
        for i in range(3):
            codes = layout.frame_codes(i, 6, 8, 12)
            w.append(codes, layout.frame_row(i), {"s0": codes.astype("float32")})
        # The fourth frame: mosaic and plane written, its row not (the writer died there).
        w.append(layout.frame_codes(3, 6, 8, 12), None, {"s0": layout.frame_codes(3, 6, 8, 12)}, row_too=False)
        w.f.flush()
        os.sync()
        w.f.close()  # closed without complete = 1: as a killed writer leaves it
        with Recording(self.path()) as rec:
            self.assertEqual(len(rec), 3)
            self.assertFalse(rec.complete)
            self.assertEqual([m["sequence"] for _, m in rec], [1, 2, 3])
            self.assertIn("not complete", rec.summary())

    def test_a_writer_killed_with_sigkill_leaves_every_flushed_frame(self):
        import numpy as np
        import recording_layout as layout
        from polard.recording import Recording
        child = subprocess.Popen([sys.executable, "-c", (
            "import sys, time; sys.path[:0] = %r\n"
            "import recording_layout as L\n"
            "w = L.LayoutWriter(%r, width=64, height=48, planes=('dolp',))\n"
            "for i in range(100000):\n"
            "    c = L.frame_codes(i, 48, 64, 12)\n"
            "    w.append(c, L.frame_row(i), {'dolp': c.astype('float32')})\n"
            "    print(i, flush=True)\n") % ([str(HERE), str(HERE.parent)], self.path())],
            stdout=subprocess.PIPE, text=True)
        try:
            for line in child.stdout:
                if int(line) >= 20:
                    break
            child.send_signal(signal.SIGKILL)
        finally:
            child.wait()
            child.stdout.close()
        self.assertEqual(child.returncode, -signal.SIGKILL)
        with Recording(self.path()) as rec:
            self.assertGreaterEqual(len(rec), 21)  # every frame whose flush returned before the kill
            self.assertFalse(rec.complete)
            for i, (codes, meta) in enumerate(rec):
                np.testing.assert_array_equal(codes, layout.frame_codes(i, 48, 64, 12))
                np.testing.assert_array_equal(rec.plane(i, "dolp"), codes.astype("float32"))
                self.assertEqual(meta["sequence"], i + 1)

    def test_a_file_still_being_written(self):
        from polard.recording import Recording, RecordingError
        child = subprocess.Popen([sys.executable, "-c", (
            "import sys, time; sys.path[:0] = %r\n"
            "import recording_layout as L\n"
            "w = L.LayoutWriter(%r)\n"
            "for i in range(3):\n"
            "    w.append(L.frame_codes(i, 6, 8, 12), L.frame_row(i))\n"
            "print('written', flush=True)\n"
            "sys.stdin.read()\n") % ([str(HERE)], self.path())],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        try:
            self.assertEqual(child.stdout.readline().strip(), "written")
            if os.environ.get("HDF5_USE_FILE_LOCKING", "").upper() != "FALSE":  # HDF5's lock, unless turned off
                with self.assertRaisesRegex(RecordingError, "another process holds it open for writing.*locking=False"):
                    Recording(self.path())
            with Recording(self.path(), locking=False) as rec:
                self.assertEqual((len(rec), rec.complete), (3, False))
                self.assertEqual(rec.frame(2)[1]["sequence"], 3)
        finally:
            child.stdin.close()
            child.wait()
            child.stdout.close()

    def test_fixed_length_string_attributes_read_as_str(self):
        import numpy as np
        import recording_layout as layout
        from polard.recording import Recording
        w = layout.LayoutWriter(self.path())
        w.f.attrs.create("camera_serial", np.bytes_(b"FIXED1"))
        w.close()
        with Recording(self.path()) as rec:
            self.assertEqual(rec.info["camera_serial"], "FIXED1")

    def test_the_command_prints_a_summary(self):
        import recording_layout as layout
        layout.write_recording(self.path(), frames=3)
        (self.dir / "junk.h5").write_text("not hdf5")
        r = subprocess.run([sys.executable, "-m", "polard.recording", "--frames", self.path(), str(self.dir / "junk.h5")],
                           capture_output=True, text=True, cwd=str(HERE.parent), timeout=60)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("PY19, Mono12p 8x6 (12 bit), 3 frame(s)", r.stdout)
        self.assertIn("duration 0.080 s, 25.00 fps", r.stdout)
        self.assertIn("2 seq 3 frame_id 1002", r.stdout)
        self.assertIn("junk.h5: cannot open as HDF5", r.stderr)


class HostileFiles(Files):
    """Each file differs from the layout in one way; the error names that attribute or dataset."""

    def refused(self, pattern, change, frame=None):
        import recording_layout as layout
        from polard.recording import Recording, RecordingError
        path = self.path("hostile-%s.h5" % self.id().rsplit(".", 1)[-1])
        layout.write_recording(path, frames=2)
        import h5py
        with h5py.File(path, "r+") as f:
            change(f)
        with self.assertRaisesRegex(RecordingError, pattern) as e:
            with Recording(path) as rec:
                rec.frame(frame or 0)
        self.assertIn(path, str(e.exception))

    def test_not_hdf5(self):
        from polard.recording import Recording, RecordingError
        Path(self.path()).write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 40)  # a signature, then nothing
        with self.assertRaisesRegex(RecordingError, "cannot open as HDF5"):
            Recording(self.path())
        with self.assertRaisesRegex(RecordingError, "cannot open as HDF5"):
            Recording(self.path("missing.h5"))

    def test_a_truncated_file(self):
        import recording_layout as layout
        from polard.recording import Recording, RecordingError
        layout.write_recording(self.path(), frames=3)
        data = Path(self.path()).read_bytes()
        Path(self.path("cut.h5")).write_bytes(data[:len(data) // 3])
        with self.assertRaises(RecordingError):
            with Recording(self.path("cut.h5")) as rec:
                for _ in rec:
                    pass

    def test_another_format(self):
        self.refused(r"polard_format is 'something-else', not 'polard-recording'",
                     lambda f: f.attrs.modify("polard_format", "something-else"))

    def test_no_format_attribute(self):
        self.refused(r"polard_format is None", lambda f: f.attrs.__delitem__("polard_format"))

    def test_a_newer_version(self):
        import numpy as np
        self.refused(r"polard_format_version is 2; this reader reads version 1",
                     lambda f: f.attrs.create("polard_format_version", np.int32(2)))

    def test_missing_attribute(self):
        self.refused(r"root attribute pixel_bits is missing", lambda f: f.attrs.__delitem__("pixel_bits"))

    def test_attribute_of_the_wrong_type(self):
        import numpy as np
        self.refused(r"root attribute width is 'wide'; accepted: int", lambda f: f.attrs.__setitem__("width", "wide"))
        self.refused(r"root attribute camera_serial is 5; accepted: str",
                     lambda f: f.attrs.create("camera_serial", np.int32(5)))

    def test_complete_frames_lost_and_array_attributes(self):
        import numpy as np
        self.refused(r"root attribute complete is 2; accepted: 0 or 1",
                     lambda f: f.attrs.create("complete", np.uint8(2)))
        self.refused(r"root attribute frames_lost is -1; accepted: an integer >= 0",
                     lambda f: f.attrs.create("frames_lost", np.int64(-1)))
        self.refused(r"root attribute extra holds 40000 values; accepted: at most 32768",
                     lambda f: f.attrs.create("extra", np.zeros(40000, np.uint8)))

    def test_pixel_bits(self):
        import numpy as np
        self.refused(r"pixel_bits is 11; accepted: 8, 10, 12, 16", lambda f: f.attrs.create("pixel_bits", np.int32(11)))

    def test_sizes(self):
        import numpy as np
        self.refused(r"width is 0; accepted: 1..65536", lambda f: f.attrs.create("width", np.int32(0)))
        self.refused(r"/mosaic has shape \(2, 6, 8\); accepted: \(frames, 6, 9\)",
                     lambda f: f.attrs.create("width", np.int32(9)))

    def test_mosaic_type(self):
        import numpy as np

        def to_float(f):
            del f["mosaic"]
            f.create_dataset("mosaic", (2, 6, 8), np.float32)
        self.refused(r"/mosaic holds float32; accepted: uint16", to_float)

    def test_missing_datasets(self):
        self.refused(r"/mosaic is missing", lambda f: f.__delitem__("mosaic"))
        self.refused(r"/frames is missing", lambda f: f.__delitem__("frames"))

    def test_frames_fields(self):
        import numpy as np

        def drop_field(f):
            del f["frames"]
            f.create_dataset("frames", (2,), np.dtype([("frame_id", "<u8")]))
        self.refused(r"/frames has no field sequence \(it has frame_id\)", drop_field)

        def narrow_field(f):
            import recording_layout as layout
            fields = [(n, "<u4" if n == "sequence" else layout.FRAME_DTYPE.fields[n][0]) for n in layout.FRAME_DTYPE.names]
            del f["frames"]
            f.create_dataset("frames", (2,), np.dtype(fields))
        self.refused(r"/frames field sequence is uint32; accepted: u8", narrow_field)

        def not_compound(f):
            del f["frames"]
            f.create_dataset("frames", (2,), np.uint64)
        self.refused(r"/frames is uint64 of shape \(2,\); accepted: a one-dimensional compound", not_compound)

    def test_plane_type_and_shape(self):
        import numpy as np

        def plane(dtype, shape):
            def change(f):
                f.attrs["planes"] = "s0"
                f.create_group("planes").create_dataset("s0", shape, dtype)
            return change
        self.refused(r"/planes/s0 holds float64; accepted: float32", plane(np.float64, (2, 6, 8)))
        self.refused(r"/planes/s0 has shape \(2, 6, 7\)", plane(np.float32, (2, 6, 7)))

        def float_validity(f):
            f.attrs["planes"] = "validity"
            f.create_group("planes").create_dataset("validity", (2, 6, 8), np.float32)
        self.refused(r"/planes/validity holds float32; accepted: uint8", float_validity)
        self.refused(r"the attribute planes names dolp but /planes/dolp is missing",
                     lambda f: f.attrs.__setitem__("planes", "dolp"))

    def test_codes_above_the_pixel_bits(self):
        def poke(f):
            f["mosaic"][1, 2, 3] = 4096
        self.refused(r"/mosaic frame 1 holds code 4096, above the 12-bit maximum 4095", poke, frame=1)


def main():
    why = missing_prerequisites()
    if why:
        print("skipped: " + why)
        return SKIP
    result = unittest.main(module=__name__, exit=False, verbosity=2).result
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
