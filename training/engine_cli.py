"""The product's own code as a subprocess: `polarctl demosaic` and `polarctl model`.

polarctl is found at $POLARCTL, else $POLAR_BUILD_DIR/client/polarctl, else
<repo>/build/client/polarctl.
"""
import os
import subprocess
import tempfile
from pathlib import Path

import cv2
import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent


class EngineError(Exception):
    pass


def polarctl_path():
    if os.environ.get("POLARCTL"):
        return Path(os.environ["POLARCTL"])
    build = Path(os.environ.get("POLAR_BUILD_DIR", REPO_ROOT / "build"))
    return build / "client" / "polarctl"


def available():
    p = polarctl_path()
    return p.is_file() and os.access(p, os.X_OK)


def run(args, timeout=600):
    exe = polarctl_path()
    if not available():
        raise EngineError("polarctl not found at %s (build it, or set POLAR_BUILD_DIR / POLARCTL)" % exe)
    r = subprocess.run([str(exe)] + [str(a) for a in args], capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise EngineError("polarctl %s failed (%d): %s%s" % (" ".join(map(str, args[:2])), r.returncode,
                                                              r.stderr.strip(), r.stdout.strip()))
    return r.stdout


def write_float_tiff(path, plane):
    if not cv2.imwrite(str(path), np.ascontiguousarray(plane, dtype=np.float32)):
        raise EngineError("cannot write %s" % path)


def read_float_tiff(path):
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.float32 or img.ndim != 2:
        raise EngineError("%s is not a single-channel 32-bit float TIFF" % path)
    return img


def phase_text(phase):
    return "%d,%d" % tuple(phase)


def methods():
    """Demosaic methods this polarctl offers (from its --help)."""
    text = subprocess.run([str(polarctl_path()), "demosaic", "--help"], capture_output=True, text=True).stdout
    for line in text.splitlines():
        if "demosaic method:" in line:
            listed = line.split("demosaic method:")[1].split("(")[0]
            return [m.strip() for m in listed.replace("|", ",").split(",") if m.strip()]
    return []


def demosaic_file(input_path, out_dir, method, model=None, phase=(0, 0), threads=1, all_planes=False,
                  precision=None, confidence=None):
    """The planes polarctl writes for one mosaic file, by name. With `confidence` = (full
    well, read noise) in electrons, also "validity" (uint8 bits) and "aolp_sigma" (radians)
    from that noise model (docs/confidence.md)."""
    args = ["demosaic", "--input", input_path, "--output-dir", out_dir, "--method", method,
            "--phase", phase_text(phase), "--no-previews"]
    if confidence is not None:
        args += ["--confidence", "--full-well", repr(float(confidence[0])), "--read-noise", repr(float(confidence[1]))]
    if method == "pfadn":
        args += ["--threads", threads]
        if model is not None:
            args += ["--model", model]
        if precision is not None:
            args += ["--precision", precision]
    if all_planes:
        args.append("--all-planes")
    run(args)
    names = ["intensity", "aolp", "dolp"] + (["s0", "s1", "s2"] if all_planes else [])
    planes = {n: read_float_tiff(Path(out_dir) / (n + ".tiff")) for n in names}
    if confidence is not None:
        planes["aolp_sigma"] = read_float_tiff(Path(out_dir) / "aolp_sigma.tiff")
        validity = cv2.imread(str(Path(out_dir) / "validity.png"), cv2.IMREAD_UNCHANGED)
        if validity is None or validity.dtype != np.uint8:
            raise EngineError("polarctl wrote no 8-bit validity.png in %s" % out_dir)
        planes["validity"] = validity
    return planes


def demosaic(mosaic, method, model=None, phase=(0, 0), threads=1, all_planes=False):
    """Demosaics a normalised float mosaic with polarctl; returns its planes by name."""
    with tempfile.TemporaryDirectory(prefix="polar-train-engine-") as d:
        src = Path(d) / "mosaic.tiff"
        write_float_tiff(src, mosaic)
        return demosaic_file(src, Path(d) / "out", method, model, phase, threads, all_planes)


def import_keras(h5, out, **options):
    args = ["model", "import-keras", h5, "-o", out]
    for k, v in options.items():
        args += ["--" + k.replace("_", "-"), v]
    return run(args)


def model_info(path):
    return run(["model", "info", path])
