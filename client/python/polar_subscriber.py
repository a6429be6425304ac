#!/usr/bin/python3
"""The old name of polard.subscriber (client/python/polard/subscriber.py), kept for scripts and imports that
put client/python on sys.path: `import polar_subscriber` is that very module, and running this file
runs its command (installed: `polar-subscriber`)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the polard package beside this file
from polard import subscriber  # noqa: E402

if __name__ == "__main__":
    sys.exit(subscriber.main())
sys.modules[__name__] = subscriber  # one module under both names: its state and its functions
