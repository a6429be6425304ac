#!/usr/bin/python3
"""Runs one training test module for CTest: `run_module.py NAME` runs test_NAME.py.

Exit status: 0 when the module passed, 1 on any failure or error, 77 (CTest's
SKIP_RETURN_CODE) when nothing could run here — PyTorch missing, or every test skipped
(their reasons are printed) — so that a test that could not run never reads as a pass."""
import importlib.util
import sys
import unittest
from pathlib import Path

SKIP = 77


def main(argv):
    if len(argv) != 2:
        print("usage: run_module.py NAME   (runs training/tests/test_NAME.py)", file=sys.stderr)
        return 2
    for module in ("torch", "numpy", "cv2"):
        if importlib.util.find_spec(module) is None:
            print("skipped: Python module %r not importable by %s (Debian packages: see docs/training.md)"
                  % (module, sys.executable))
            return SKIP
    tests = Path(__file__).resolve().parent
    repo = tests.parents[1]
    sys.path.insert(0, str(repo))
    suite = unittest.defaultTestLoader.discover(str(tests), pattern="test_%s.py" % argv[1])
    result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)
    if result.testsRun == 0:
        print("no tests found in test_%s.py" % argv[1])
        return 1
    if not result.wasSuccessful():
        return 1
    for test, reason in result.skipped:
        print("skipped: %s: %s" % (test.id(), reason))
    return SKIP if len(result.skipped) == result.testsRun else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
