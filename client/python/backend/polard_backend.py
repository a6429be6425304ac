"""PEP 517 / PEP 660 build backend of the polard Python package, standard library only.

Why not setuptools: pip builds in an isolated environment and would fetch setuptools from a
package index for it, which this project's machines cannot reach. pyproject.toml names this
file (backend-path = ["backend"], requires = []), so `pip install ./client/python` needs no
network.

The wheel holds polard/*.py, the generated polar.v1 protobuf modules under polard/_proto
(from protoc on the .proto files: proto/ beside pyproject.toml in an sdist, else ../../proto
of the checkout; failing protoc, a polar_proto_python build's copies from
$POLAR_PROTO_PYTHON_DIR or $POLAR_BUILD_DIR/proto/python), and the metadata and console
scripts of pyproject.toml's [project] table. An editable install (`pip install -e`) puts this
folder on sys.path with a .pth file instead.
"""
import base64
import hashlib
import io
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # client/python (or the unpacked sdist)
PACKAGE = "polard"
PROTOS = ("frame.proto", "control.proto")  # what polard.subscriber imports (control imports frame)


def _project():
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def _dist_name():
    p = _project()
    return "%s-%s" % (p["name"].replace("-", "_"), p["version"])


def _metadata():
    p = _project()
    lines = ["Metadata-Version: 2.1", "Name: %s" % p["name"], "Version: %s" % p["version"],
             "Summary: %s" % p.get("description", "")]
    if "requires-python" in p:
        lines.append("Requires-Python: %s" % p["requires-python"])
    lines += ["Requires-Dist: %s" % d for d in p.get("dependencies", [])]
    readme = ROOT / p["readme"] if "readme" in p else None
    if readme is not None and readme.is_file():
        lines.append("Description-Content-Type: text/markdown")
        return "\n".join(lines) + "\n\n" + readme.read_text(encoding="utf-8")
    return "\n".join(lines) + "\n"


def _entry_points():
    scripts = _project().get("scripts", {})
    if not scripts:
        return ""
    return "[console_scripts]\n" + "".join("%s = %s\n" % kv for kv in sorted(scripts.items()))


def _dist_info_files():
    """{name in .dist-info: bytes}, RECORD left out."""
    files = {"METADATA": _metadata().encode(),
             "WHEEL": b"Wheel-Version: 1.0\nGenerator: polard_backend\nRoot-Is-Purelib: true\nTag: py3-none-any\n",
             "top_level.txt": (PACKAGE + "\n").encode()}
    entry_points = _entry_points()
    if entry_points:
        files["entry_points.txt"] = entry_points.encode()
    return files


def _proto_modules():
    """{path inside polard/_proto: bytes} of the generated polar.v1 modules, or {} with a warning."""
    for sources in (ROOT / "proto", ROOT.parents[1] / "proto"):
        if all((sources / "polar" / "v1" / n).is_file() for n in PROTOS):
            break
    else:
        sources = None
    protoc = shutil.which("protoc")
    if sources is not None and protoc is not None:
        with tempfile.TemporaryDirectory(prefix="polard-wheel-proto-") as out:
            r = subprocess.run([protoc, "-I", str(sources), "--python_out=" + out] +
                               [str(sources / "polar" / "v1" / n) for n in PROTOS], capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError("protoc failed on %s: %s" % (sources, r.stderr.strip()))
            return {str(p.relative_to(out)): p.read_bytes() for p in sorted(Path(out).rglob("*.py"))}
    prebuilt = [os.environ.get("POLAR_PROTO_PYTHON_DIR")]
    if os.environ.get("POLAR_BUILD_DIR"):
        prebuilt.append(str(Path(os.environ["POLAR_BUILD_DIR"]) / "proto" / "python"))
    for d in filter(None, prebuilt):
        names = ["polar/v1/%s_pb2.py" % n[:-len(".proto")] for n in PROTOS]
        if all((Path(d) / n).is_file() for n in names):
            return {n: (Path(d) / n).read_bytes() for n in names}
    print("polard_backend: no protoc (Debian protobuf-compiler) and no built polar.v1 modules "
          "($POLAR_PROTO_PYTHON_DIR): the wheel carries none; polard.subscriber will look for them at run time",
          file=sys.stderr)
    return {}


def _record_line(name, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return "%s,sha256=%s,%d" % (name, digest, len(data))


def _write_wheel(wheel_directory, files):
    """files: {archive name: bytes}; adds the .dist-info and RECORD, returns the wheel's file name."""
    dist = _dist_name()
    info = dist + ".dist-info"
    files = dict(files)
    for name, data in _dist_info_files().items():
        files["%s/%s" % (info, name)] = data
    record = [_record_line(n, d) for n, d in files.items()] + ["%s/RECORD,," % info]
    files["%s/RECORD" % info] = ("\n".join(record) + "\n").encode()
    wheel = "%s-py3-none-any.whl" % dist
    with zipfile.ZipFile(Path(wheel_directory) / wheel, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files.items():
            zi = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))  # reproducible
            zi.external_attr = 0o644 << 16
            zi.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(zi, data)
    return wheel


def _package_files():
    return {"%s/%s" % (PACKAGE, p.relative_to(ROOT / PACKAGE).as_posix()): p.read_bytes()
            for p in sorted((ROOT / PACKAGE).rglob("*.py")) if "__pycache__" not in p.parts}


# -- PEP 517 hooks ------------------------------------------------------------------------------
def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    info = Path(metadata_directory) / (_dist_name() + ".dist-info")
    info.mkdir(parents=True, exist_ok=True)
    for name, data in _dist_info_files().items():
        (info / name).write_bytes(data)
    return info.name


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    files = _package_files()
    for name, data in _proto_modules().items():
        files["%s/_proto/%s" % (PACKAGE, name)] = data
    return _write_wheel(wheel_directory, files)


def build_sdist(sdist_directory, config_settings=None):
    dist = _dist_name()
    name = dist + ".tar.gz"
    members = [ROOT / "pyproject.toml", ROOT / "README.md", Path(__file__).resolve()]
    members += [p for p in sorted((ROOT / PACKAGE).rglob("*.py")) if "__pycache__" not in p.parts]
    with tarfile.open(Path(sdist_directory) / name, "w:gz", format=tarfile.PAX_FORMAT) as tar:
        for p in members:
            tar.add(str(p), arcname="%s/%s" % (dist, p.relative_to(ROOT).as_posix()))
        for n in PROTOS:  # the schema travels along, so a wheel built from the sdist has the modules
            source = ROOT / "proto" / "polar" / "v1" / n
            if not source.is_file():
                source = ROOT.parents[1] / "proto" / "polar" / "v1" / n
            if source.is_file():
                tar.add(str(source), arcname="%s/proto/polar/v1/%s" % (dist, n))
        pkg_info = _metadata().encode()
        ti = tarfile.TarInfo("%s/PKG-INFO" % dist)
        ti.size = len(pkg_info)
        tar.addfile(ti, io.BytesIO(pkg_info))
    return name


# -- PEP 660 hooks (pip install -e) ---------------------------------------------------------------
def get_requires_for_build_editable(config_settings=None):
    return []


def prepare_metadata_for_build_editable(metadata_directory, config_settings=None):
    return prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    # This folder on sys.path: polard (and the old polar_*.py names) import from the checkout.
    return _write_wheel(wheel_directory, {"%s_editable.pth" % PACKAGE: (str(ROOT) + "\n").encode()})
