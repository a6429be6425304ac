"""The old name of polard.curve (client/python/polard/curve.py), kept for imports that put
client/python on sys.path: `import polar_curve` is that very module."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the polard package beside this file
from polard import curve  # noqa: E402

sys.modules[__name__] = curve  # one module under both names: its state and its functions
