#!/usr/bin/python3
"""The polard package as a user gets it: `pip install ./client/python` into a fresh
`python3 -m venv --system-site-packages` in a temporary folder, with PIP_NO_INDEX=1 (so the
install fails if pip would fetch anything: the build backend or a dependency), then the two
five-line scripts of the README (README.md and client/python/README.md carry the same two,
taken from there) run by that venv's Python outside the checkout: the read script on an
h5py-written recording and, when polarctl record writes HDF5, on one from polard's C++ writer;
the subscribe script against polard serving polar-fake-camera. Also the console scripts, the
old file names, and an editable install.

Run by CTest (client/CMakeLists.txt, client.python_package) as /usr/bin/python3 with
POLAR_BUILD_DIR set; by hand:
POLAR_BUILD_DIR=build /usr/bin/python3 client/python/tests/test_package.py
Exit status 0 passed, 1 failed, 77 (CTest's skip code) when nothing could run here."""
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
PYTHON_DIR = HERE.parent
REPO = HERE.parents[2]
BUILD = Path(os.environ.get("POLAR_BUILD_DIR", REPO / "build"))
SKIP = 77
READMES = (REPO / "README.md", PYTHON_DIR / "README.md")

sys.path.insert(0, str(HERE))  # recording_layout, test_polar_subscriber's fixture


def missing_prerequisites():
    for m in ("numpy", "h5py", "zmq", "google.protobuf", "venv", "ensurepip"):
        try:
            if importlib.util.find_spec(m) is None:
                return "Python module %r not importable by %s" % (m, sys.executable)
        except ModuleNotFoundError:
            return "Python module %r not importable by %s" % (m, sys.executable)
    return None


def readme_script(name):
    """The ```python block after '<!-- tested by ...test_package.py: NAME -->', the same in both READMEs."""
    found = []
    for readme in READMES:
        m = re.search(r"<!-- tested by [^>]*test_package\.py: %s -->\n```python\n(.*?)```" % name,
                      readme.read_text(), re.S)
        if m is None:
            raise AssertionError("%s has no '%s' script marked for test_package.py" % (readme, name))
        found.append(m.group(1))
    if found[0] != found[1]:
        raise AssertionError("the '%s' scripts of %s and %s differ" % (name, READMES[0], READMES[1]))
    return found[0]


def user_env():
    """The environment of a user of the installed package: nothing pointing into this checkout."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "POLAR_BUILD_DIR", "POLAR_PROTO_PYTHON_DIR", "VIRTUAL_ENV")}
    env.update(PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1", PYTHONDONTWRITEBYTECODE="1")
    return env


def make_venv(directory):
    r = subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(directory)],
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        raise RuntimeError("python3 -m venv failed:\n" + r.stdout + r.stderr)
    return directory / "bin"


class Installed(unittest.TestCase):
    """One venv with `pip install ./client/python` for the class (and the subscribe test below)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="polard-package-test-")
        cls.dir = Path(cls.tmp.name)
        cls.bin = make_venv(cls.dir / "venv")
        # The README's command, from the checkout's root.
        r = subprocess.run([str(cls.bin / "pip"), "install", "./client/python"], cwd=str(REPO),
                           capture_output=True, text=True, timeout=600, env=user_env())
        if r.returncode != 0:
            cls.tmp.cleanup()
            raise RuntimeError("pip install ./client/python failed:\n" + r.stdout + r.stderr)
        cls.pip_output = r.stdout + r.stderr
        cls.work = cls.dir / "work"  # a folder outside the checkout: nothing imports from it
        cls.work.mkdir()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def run_python(self, code, *args, timeout=120):
        return subprocess.run([str(self.bin / "python"), "-c", code] + list(args), cwd=str(self.work),
                              capture_output=True, text=True, timeout=timeout, env=user_env())


class Install(Installed):
    def test_the_package_comes_from_the_venv_with_its_protobuf_modules(self):
        self.assertIn("Successfully installed polard-0.1.0", self.pip_output)
        r = self.run_python("import polard, polard.subscriber as s, polard.recording, polard.curve\n"
                            "f, c = s.load_protos()\n"
                            "print(polard.__file__); print(f.__file__); print(c.__file__)")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        site = str(self.dir / "venv" / "lib")
        lines = r.stdout.split()
        self.assertEqual(len(lines), 3, r.stdout)
        for line in lines:
            self.assertTrue(line.startswith(site), "%s is not in the venv (%s)" % (line, site))
        self.assertTrue(lines[1].endswith("polard/_proto/polar/v1/frame_pb2.py"), lines[1])

    def test_the_read_script_on_an_h5py_written_recording(self):
        import recording_layout as layout
        layout.write_recording(str(self.work / "REC.h5"), frames=3, width=8, height=6, bits=12, phase=(1, 1))
        r = self.run_python(readme_script("read"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual(lines[0], "PY19 Mono12p 3 frames, 0 lost")
        self.assertEqual(len(lines), 4, r.stdout)
        for i, line in enumerate(lines[1:]):
            seq, t = layout.frame_row(i)[1], layout.frame_row(i)[3]
            top = int(layout.frame_codes(i, 6, 8, 12).max())
            self.assertEqual(line, "%d %d (1, 1) (6, 8) %d" % (seq, t, top))

    def test_console_scripts_and_the_old_names(self):
        import recording_layout as layout
        layout.write_recording(str(self.work / "summary.h5"), frames=2)
        r = subprocess.run([str(self.bin / "polar-recording"), "summary.h5"], cwd=str(self.work),
                           capture_output=True, text=True, timeout=60, env=user_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("PY19, Mono12p 8x6 (12 bit), 2 frame(s)", r.stdout)
        for command in ("polar-subscriber", "polar-viewer"):
            r = subprocess.run([str(self.bin / command), "--help"], capture_output=True, text=True, timeout=60,
                               env=user_env())
            self.assertEqual(r.returncode, 0, command + ": " + r.stdout + r.stderr)
            self.assertIn("--control", r.stdout)
        # The old names (bench/live, scripts, docs): the files run, and import as the same modules.
        for old in ("polar_subscriber.py", "polar_viewer.py"):
            r = subprocess.run(["/usr/bin/python3", str(PYTHON_DIR / old), "--help"], capture_output=True,
                               text=True, timeout=60)
            self.assertEqual(r.returncode, 0, old + ": " + r.stdout + r.stderr)
        r = subprocess.run(["/usr/bin/python3", "-c", "import sys; sys.path.insert(0, %r)\n"
                            "import polar_subscriber, polar_curve, polar_viewer, polard.subscriber, polard.curve\n"
                            "assert polar_subscriber is polard.subscriber and polar_curve is polard.curve\n"
                            "assert polar_viewer.polar_subscriber is polard.subscriber\n"
                            "assert polar_subscriber.PolarWireError is polar_curve.PolarWireError" % str(PYTHON_DIR)],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def test_an_sdist_builds_a_wheel_that_carries_the_protobuf_modules(self):
        import tarfile
        import zipfile
        out = self.dir / "sdist"
        out.mkdir()
        r = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r)\nimport polard_backend\n"
                            "print(polard_backend.build_sdist(%r))" % (str(PYTHON_DIR / "backend"), str(out))],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with tarfile.open(out / r.stdout.strip()) as tar:
            names = tar.getnames()
            self.assertIn("polard-0.1.0/proto/polar/v1/control.proto", names)
            self.assertIn("polard-0.1.0/PKG-INFO", names)
            tar.extractall(out)
        r = subprocess.run([str(self.bin / "pip"), "wheel", "--no-deps", "-w", str(out / "wheels"),
                            str(out / "polard-0.1.0")], cwd=str(self.work), capture_output=True, text=True,
                           timeout=600, env=user_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with zipfile.ZipFile(out / "wheels" / "polard-0.1.0-py3-none-any.whl") as z:
            names = z.namelist()
        for name in ("polard/recording.py", "polard/_proto/polar/v1/frame_pb2.py",
                     "polard/_proto/polar/v1/control_pb2.py", "polard-0.1.0.dist-info/entry_points.txt"):
            self.assertIn(name, names)

    def test_an_editable_install_imports_the_checkout(self):
        bin_ = make_venv(self.dir / "venv-editable")
        r = subprocess.run([str(bin_ / "pip"), "install", "-e", "./client/python"], cwd=str(REPO),
                           capture_output=True, text=True, timeout=600, env=user_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        r = subprocess.run([str(bin_ / "python"), "-c", "import polard.recording; print(polard.recording.__file__)"],
                           cwd=str(self.work), capture_output=True, text=True, timeout=60, env=user_env())
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(r.stdout.strip(), str(PYTHON_DIR / "polard" / "recording.py"))


class CxxReaderAgrees(unittest.TestCase):
    """polard's C++ reader (polarctl info --json) and polard.recording on the same h5py-written files:
    the layout helper of these tests is the layout the C++ side reads."""

    def setUp(self):
        polarctl = BUILD / "client/polarctl"
        if not polarctl.is_file():
            self.skipTest("client/polarctl is not built (POLAR_BUILD_DIR=%s)" % BUILD)
        r = subprocess.run([str(polarctl), "info", "--help"], capture_output=True, text=True, timeout=60)
        if "--json" not in r.stdout + r.stderr:
            self.skipTest("this polarctl has no info --json")
        self.tmp = tempfile.TemporaryDirectory(prefix="polard-package-cxx-")
        self.addCleanup(self.tmp.cleanup)

    def info(self, path):
        import json
        r = subprocess.run([str(BUILD / "client/polarctl"), "info", "--json", str(path)], capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return json.loads(r.stdout)

    def test_a_complete_file_and_one_left_by_a_killed_writer(self):
        import numpy as np
        import recording_layout as layout
        sys.path.insert(0, str(PYTHON_DIR))
        from polard.recording import Recording
        path = Path(self.tmp.name) / "rec.h5"
        w = layout.LayoutWriter(str(path), planes=("s0", "dolp"))
        for i in range(3):
            codes = layout.frame_codes(i, 6, 8, 12)
            w.append(codes, layout.frame_row(i, (1, 0)), {"s0": codes.astype(np.float32), "dolp": codes / 4095.0})
        w.add_loss(3, 2, 1)
        w.add_loss(3, 4, 2)
        w.close(complete=True)
        killed = Path(self.tmp.name) / "killed.h5"
        w = layout.LayoutWriter(str(killed))
        for i in range(4):
            w.append(layout.frame_codes(i, 6, 8, 12), layout.frame_row(i), row_too=i < 3)
        w.f.close()  # no complete = 1: as a killed writer leaves it, the fourth row missing
        for p, complete in ((path, True), (killed, False)):
            with self.subTest(file=p.name):
                cxx = self.info(p)
                with Recording(p) as rec:
                    self.assertEqual(cxx["frames"], len(rec))
                    self.assertEqual(cxx["complete"], rec.complete)
                    self.assertEqual(rec.complete, complete)
                    self.assertEqual(cxx["planes"], rec.planes)
                    self.assertEqual(cxx["frames_lost"], rec.frames_lost)
                    by_cause = {}
                    for loss in rec.losses:
                        by_cause[loss["cause"]] = by_cause.get(loss["cause"], 0) + loss["count"]
                    self.assertEqual({k: v for k, v in cxx["lost_by_cause"].items() if v}, by_cause)
                    for key in ("camera_serial", "pixel_format", "pixel_bits", "width", "height", "source",
                                "created_utc", "compression"):
                        self.assertEqual(cxx[key], rec.info[key], key)
                    self.assertEqual((cxx["first_sequence"], cxx["last_sequence"]),
                                     (rec.metadata(0)["sequence"], rec.metadata(-1)["sequence"]))


class LiveDaemon(Installed):
    """The subscribe script against polard + polar-fake-camera (test_polar_subscriber's fixture), and
    the read script on a recording polard's C++ writer made (polarctl record -o REC.h5)."""

    @classmethod
    def setUpClass(cls):
        binaries = ("tests/polar-fake-camera", "daemon/polard", "client/polarctl")
        missing = [b for b in binaries if not (BUILD / b).is_file()]
        if missing:
            raise unittest.SkipTest("%s not built (POLAR_BUILD_DIR=%s)" % (", ".join(missing), BUILD))
        super().setUpClass()
        from test_polar_subscriber import DaemonFixture

        # polard's own recorder ([record] directory), when this build has it.
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--on-daemon", "x.h5", "--help"],
                           capture_output=True, text=True, timeout=60)
        cls.record_dir = cls.dir / "daemon-recordings" if "[record] directory" in r.stdout else None
        if cls.record_dir is not None:
            cls.record_dir.mkdir()

        class Daemon(DaemonFixture):
            planes = "intensity,aolp,dolp,raw"
            security = "[record]\ndirectory = %s\n" % cls.record_dir if cls.record_dir else ""
        cls.daemon = Daemon
        try:
            try:
                Daemon.setUpClass()
            except RuntimeError as e:
                if "unknown group [record]" not in str(e):
                    raise
                Daemon.security, cls.record_dir = "", None  # a polard older than its polarctl
                Daemon.setUpClass()
        except Exception:
            super().tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        cls.daemon.tearDownClass()
        super().tearDownClass()

    def stream_codes(self):
        """The raw plane of one published frame as sensor codes (the scene is still and noiseless)."""
        import numpy as np
        sys.path.insert(0, str(PYTHON_DIR))
        from polard.subscriber import Subscriber
        with Subscriber(self.daemon.publish, self.daemon.serial, timeout=15) as sub:
            header, planes = sub.receive()
        return np.rint(planes["raw"] * 4095).astype(np.uint16), planes

    def test_a_recording_polard_made_itself(self):
        if self.record_dir is None:
            self.skipTest("this polarctl or polard has no record --on-daemon")
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--on-daemon", "daemon.h5", "--frames", "3",
                            "--endpoint", self.daemon.control], capture_output=True, text=True, timeout=180)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        raw, _ = self.stream_codes()
        self.check_cxx_recording(self.record_dir / "daemon.h5", raw, "none")

    def test_the_subscribe_script(self):
        script = readme_script("subscribe")
        self.assertIn('"tcp://127.0.0.1:5556"', script)
        r = self.run_python(script.replace('"tcp://127.0.0.1:5556"', repr(self.daemon.control)), timeout=180)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = r.stdout.splitlines()
        self.assertEqual(len(lines), 5, r.stdout)
        sequences = []
        for line in lines:
            seq, frame_id, shape, mean = re.fullmatch(r"(\d+) (\d+) (\(256, 320\)) (\S+)", line).groups()
            self.assertGreater(float(mean), 0.0)  # the spheres scene is polarized
            sequences.append(int(seq))
        self.assertEqual(sequences, sorted(sequences))

    def test_the_read_script_on_a_recording_of_polarctl_record(self):
        help_text = subprocess.run([str(BUILD / "client/polarctl"), "record", "--help"], capture_output=True,
                                   text=True, timeout=60).stdout
        if ".h5" not in help_text:
            self.skipTest("this polarctl record writes no HDF5 (-o REC.h5)")
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--endpoint", self.daemon.control,
                            "-o", str(self.work / "REC.h5"), "--frames", "3"],
                           capture_output=True, text=True, timeout=180)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        r = self.run_python(readme_script("read"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = r.stdout.splitlines()
        # A loaded machine may lose stream messages: they are the file's losses, not an error here.
        self.assertRegex(lines[0], r"^%s Mono12p 3 frames, \d+ lost$" % self.daemon.serial)
        self.assertEqual(len(lines), 4, r.stdout)
        for line in lines[1:]:
            seq, t, phase, shape, top = re.fullmatch(r"(\d+) (\d+) (\(\d, \d\)) (\(256, 320\)) (\d+)", line).groups()
            self.assertLessEqual(int(top), 4095)
            self.assertGreater(int(top), 0)
        # The C++ writer's frames, as this reader gives them, against the stream's raw plane: the
        # fake camera's scene is still and noiseless, so every frame has the same codes.
        import numpy as np
        raw, planes = self.stream_codes()
        # Compressed too (HDF5's built-in filters, which h5py decodes).
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--endpoint", self.daemon.control,
                            "-o", str(self.work / "REC-deflate.h5"), "--frames", "3", "--compression", "shuffle-deflate:1"],
                           capture_output=True, text=True, timeout=180)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for name, compression in (("REC.h5", "none"), ("REC-deflate.h5", "shuffle-deflate")):
            with self.subTest(name=name):
                self.check_cxx_recording(self.work / name, raw, compression)
        # polarctl demosaic's batch output (planes s0, aolp, dolp beside the input's mosaic and rows),
        # against the planes polard published for the same codes with the same method.
        help_text = subprocess.run([str(BUILD / "client/polarctl"), "demosaic", "--help"], capture_output=True,
                                   text=True, timeout=60).stdout
        if "OUT.h5" not in help_text:
            return
        r = subprocess.run([str(BUILD / "client/polarctl"), "demosaic", "--input", str(self.work / "REC.h5"),
                            "--output", str(self.work / "OUT.h5"), "--method", "bilinear"],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        from polard.recording import Recording
        with Recording(self.work / "REC.h5") as rec, Recording(self.work / "OUT.h5") as out:
            self.assertEqual(len(out), len(rec))
            self.assertEqual(out.planes, ["s0", "aolp", "dolp"])
            for i in range(len(out)):
                np.testing.assert_array_equal(out.codes(i), rec.codes(i))
                self.assertEqual(out.metadata(i), rec.metadata(i))
                s0, dolp = out.plane(i, "s0"), out.plane(i, "dolp")
                self.assertEqual((s0.dtype, s0.shape), (np.dtype(np.float32), (256, 320)))
                np.testing.assert_allclose(s0, planes["intensity"], atol=1e-3)
                np.testing.assert_allclose(dolp, planes["dolp"], atol=1e-3)

    def check_cxx_recording(self, path, raw, compression):
        import numpy as np
        from polard.recording import Recording
        with Recording(path) as rec:
            self.assertTrue(rec.complete)
            self.assertEqual((rec.bits, rec.width, rec.height, rec.info["camera_serial"]), (12, 320, 256, self.daemon.serial))
            self.assertTrue(rec.info["compression"].startswith(compression), rec.info["compression"])
            self.assertEqual(rec.frames_lost, sum(loss["count"] for loss in rec.losses))
            previous = None
            for codes, meta in rec:
                np.testing.assert_array_equal(codes, raw)
                if previous is not None:  # consecutive, or the gap counted on the frame
                    self.assertEqual(meta["sequence"], previous + 1 + meta["lost_before"])
                previous = meta["sequence"]


def main():
    why = missing_prerequisites()
    if why:
        print("skipped: " + why)
        return SKIP
    result = unittest.main(module=__name__, exit=False, verbosity=2).result
    if not result.wasSuccessful():
        return 1
    return SKIP if result.testsRun and len(result.skipped) == result.testsRun else 0


if __name__ == "__main__":
    sys.exit(main())
