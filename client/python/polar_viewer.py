#!/usr/bin/python3
"""The old name of polard.viewer (client/python/polard/viewer.py), kept for scripts and imports that
put client/python on sys.path: `import polar_viewer` is that very module, and running this file
runs its command (installed: `polar-viewer`)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the polard package beside this file
from polard import viewer  # noqa: E402

if __name__ == "__main__":
    sys.exit(viewer.main())
sys.modules[__name__] = viewer  # one module under both names: its state and its functions
