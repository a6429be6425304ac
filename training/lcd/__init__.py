"""The PFADN paper's per-camera training data from an LCD screen (docs/lcd-calibration.md):
acquisition through polard, ground truth from a session, and before/after evaluation."""
