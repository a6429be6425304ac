"""Model files written and read by the Python side (proto/polar/v1/model.proto)."""
import os
import subprocess
import tempfile
import unittest
import zlib
from pathlib import Path

import numpy as np
import torch

from training import model_file, network_spec, pfadn_torch

torch.set_num_threads(1)


def random_model(seed=0, **kw):
    return model_file.ModelFile(name="t", tensors=pfadn_torch.export_tensors(pfadn_torch.random_network(seed)), **kw)


class ModelFileRoundTrip(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.path = Path(self.tmp.name) / "m.pfadn"

    def tearDown(self):
        self.tmp.cleanup()

    def test_round_trip_keeps_everything(self):
        m = random_model(1, aolp_sign=-1, intensity_meaning="half_s0", input_scale=0.5, mosaic_phase=(1, 0),
                         provenance=model_file.Provenance("src", "data", "2026-01-02", "SN123", "tool", "notes"))
        model_file.save_model_file(m, self.path)
        r = model_file.load_model_file(self.path)
        self.assertEqual((r.name, r.aolp_sign, r.intensity_meaning, r.input_scale, r.mosaic_phase),
                         ("t", -1, "half_s0", 0.5, (1, 0)))
        self.assertEqual(r.provenance, m.provenance)
        self.assertEqual(r.cell_angles(), [45, 90, 0, 135])
        self.assertEqual(set(r.tensors), {n for n, _ in network_spec.expected_tensors()})
        for k, v in m.tensors.items():
            np.testing.assert_array_equal(r.tensors[k], v)
        self.assertAlmostEqual(r.intensity_to_s0(), 4.0)

    def test_file_starts_with_magic_and_sensor_layout(self):
        model_file.save_model_file(random_model(), self.path)
        data = self.path.read_bytes()
        self.assertEqual(data[:5], bytes([0x0D, 0x50, 0x46, 0x44, 0x4E]))
        self.assertEqual(model_file.load_model_file(self.path).cell_angles(), [90, 45, 135, 0])

    def test_corruption_is_detected(self):
        model_file.save_model_file(random_model(), self.path)
        data = bytearray(self.path.read_bytes())
        # flip one bit in the last tensor's float data (well inside the file)
        data[len(data) - 40] ^= 0x01
        with self.assertRaisesRegex(model_file.ModelFileError, "CRC-32|corrupted"):
            model_file.parse_model(bytes(data), "x")
        with self.assertRaisesRegex(model_file.ModelFileError, "magic"):
            model_file.parse_model(b"\x00" + bytes(data[1:]), "x")
        with self.assertRaisesRegex(model_file.ModelFileError, "truncated|corrupted|CRC"):
            model_file.parse_model(bytes(data[: len(data) // 2]), "x")

    def test_validation_names_the_problem(self):
        m = random_model()
        del m.tensors["ang.head_v.bias"]
        with self.assertRaisesRegex(model_file.ModelFileError, "ang.head_v.bias.*missing"):
            model_file.save_model_file(m, self.path)
        m = random_model()
        m.tensors["int.map1.kernel"] = np.zeros((3, 3, 12, 11), np.float32)
        with self.assertRaisesRegex(model_file.ModelFileError, r"int.map1.kernel.*\[3, 3, 12, 11\]"):
            m.validate()
        m = random_model()
        m.tensors["int.map1.bias"][3] = np.nan
        with self.assertRaisesRegex(model_file.ModelFileError, "non-finite"):
            m.validate()
        with self.assertRaisesRegex(model_file.ModelFileError, "AoLP sign"):
            random_model(aolp_sign=0).validate()

    def test_crc_is_zlib_crc32(self):
        model_file.save_model_file(random_model(), self.path)
        pb = model_file.model_pb2()
        msg = pb.ModelFile()
        msg.ParseFromString(self.path.read_bytes())
        for t in msg.tensors:
            self.assertEqual(t.crc32, zlib.crc32(t.data) & 0xFFFFFFFF)

    def test_schema_module_from_a_configured_directory(self):
        out = Path(self.tmp.name) / "py"
        out.mkdir()
        subprocess.run(["protoc", "-I", str(model_file.PROTO_DIR), "--python_out=" + str(out),
                        str(model_file.PROTO_DIR / "polar" / "v1" / "model.proto")], check=True)
        saved = model_file._pb2
        old = os.environ.get("POLAR_PROTO_PYTHON_DIR")
        try:
            model_file._pb2 = None
            os.environ["POLAR_PROTO_PYTHON_DIR"] = str(out)
            pb = model_file.model_pb2()
            self.assertTrue(pb.__file__.startswith(str(out)))
            model_file.save_model_file(random_model(), self.path)
            model_file.load_model_file(self.path)
        finally:
            model_file._pb2 = saved
            if old is None:
                os.environ.pop("POLAR_PROTO_PYTHON_DIR", None)
            else:
                os.environ["POLAR_PROTO_PYTHON_DIR"] = old


if __name__ == "__main__":
    unittest.main()
