"""A small client of a running polard through the `polarctl` binary: status, camera features
(get/set), snapshots into a directory, and locking the exposure for an LCD session.

The binary is --polarctl PATH, else $POLAR_BUILD_DIR/client/polarctl, else `polarctl` on PATH.
Every failure raises PolarctlError with the command line and polarctl's own stderr (which names
what polard refused and what it accepts)."""
import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

# What a snapshot directory keeps: the session needs the raw codes and the frame's header only
# (the float planes of a full-sensor snapshot are ~100 MB per frame).
SNAPSHOT_KEEP = ("raw.png", "metadata.json")
AUTO_FEATURES = ("ExposureAuto", "GainAuto")


class PolarctlError(RuntimeError):
    """polarctl failed or could not be run; the message says which command and why."""


def find_polarctl(explicit=None):
    """The polarctl binary: `explicit`, else $POLAR_BUILD_DIR/client/polarctl, else on PATH."""
    if explicit:
        p = Path(explicit)
        if not p.is_file() or not os.access(p, os.X_OK):
            raise PolarctlError("--polarctl %s: not an executable file" % explicit)
        return str(p)
    build = os.environ.get("POLAR_BUILD_DIR")
    if build:
        p = Path(build) / "client" / "polarctl"
        if p.is_file() and os.access(p, os.X_OK):
            return str(p)
    found = shutil.which("polarctl")
    if found:
        return found
    raise PolarctlError("polarctl not found: give --polarctl PATH, set POLAR_BUILD_DIR to a build directory "
                        "(with client/polarctl), or put polarctl on PATH"
                        + (" ($POLAR_BUILD_DIR=%s has no client/polarctl)" % build if build else ""))


def feature_value(feature):
    """The Python value of one GetFeatureReply feature (its value is a oneof)."""
    v = feature.get("value", {})
    for key in ("float_value", "bool_value", "string_value"):
        if key in v:
            return v[key]
    if "int_value" in v:
        return int(v["int_value"])  # protobuf's JSON writes 64-bit integers as strings
    return 0  # proto3 leaves a zero value out


class Polard:
    """One polard, addressed by `endpoint` (tcp://HOST:PORT) or `serial` (+ config_dir)."""

    def __init__(self, endpoint=None, serial=None, polarctl=None, config_dir=None, timeout_ms=5000,
                 server_key=None, client_key=None):
        if (endpoint is None) == (serial is None):
            raise PolarctlError("give exactly one of --endpoint URL and --serial S")
        self.binary = find_polarctl(polarctl)
        self.target = ["--endpoint", endpoint] if endpoint else ["--serial", serial]
        if serial and config_dir:
            self.target += ["--config-dir", str(config_dir)]
        self.target += ["--timeout", str(int(timeout_ms))]
        if server_key:
            self.target += ["--server-key", str(server_key)]
        if client_key:
            self.target += ["--client-key", str(client_key)]
        self.timeout_s = max(10.0, 3 * timeout_ms / 1000.0)
        self.describe = endpoint or ("serial " + serial)

    def run(self, command, *args):
        """stdout of `polarctl COMMAND <target> ARGS`; PolarctlError with its stderr on failure."""
        argv = [self.binary, command] + self.target + [str(a) for a in args]
        try:
            r = subprocess.run(argv, capture_output=True, text=True, timeout=self.timeout_s)
        except subprocess.TimeoutExpired:
            raise PolarctlError("`%s` did not finish in %.0f s" % (" ".join(argv), self.timeout_s)) from None
        except OSError as e:
            raise PolarctlError("cannot run %s: %s" % (self.binary, e)) from None
        if r.returncode in (-signal.SIGINT, 128 + signal.SIGINT):
            raise KeyboardInterrupt()  # Ctrl-C reached polarctl too (the terminal's process group)
        if r.returncode != 0:
            err = (r.stderr.strip() or r.stdout.strip() or "no output")
            raise PolarctlError("`polarctl %s` (polard at %s) failed with exit status %d: %s"
                                % (" ".join([command] + [str(a) for a in args]), self.describe, r.returncode, err))
        return r.stdout

    def status(self):
        """`polarctl status --json` as a dict."""
        return self._json(self.run("status", "--json"), "status")

    def get(self, *names):
        """{name: feature dict (value, unit, writable, ...)} of the named camera features."""
        reply = self._json(self.run("get", "--json", *names), "get")
        return {f["name"]: f for f in reply.get("features", [])}

    def get_values(self, *names):
        return {n: feature_value(f) for n, f in self.get(*names).items()}

    def has_feature(self, name):
        """False when polard refuses `name` as unknown (its accepted list is in the error)."""
        try:
            self.get(name)
            return True
        except PolarctlError as e:
            if "UNKNOWN_FEATURE" in str(e):
                return False
            raise

    def set(self, name, value, value_type=None):
        """Sets one feature; returns its value as polard read it back."""
        args = ["--json"] + (["--type", value_type] if value_type else []) + [name, value]
        reply = self._json(self.run("set", *args), "set")
        return feature_value(reply.get("feature", {}))

    def snapshot(self, directory):
        """Saves the next full frame into `directory` (raw.png + metadata.json; the other files
        polarctl writes are removed). Returns the frame's metadata dict."""
        directory = Path(directory)
        if directory.exists():
            shutil.rmtree(directory)
        directory.parent.mkdir(parents=True, exist_ok=True)
        self.run("snapshot", "-o", str(directory))
        for p in directory.iterdir():
            if p.name not in SNAPSHOT_KEEP:
                if p.is_dir():
                    shutil.rmtree(p)
                else:
                    p.unlink()
        try:
            meta = json.loads((directory / "metadata.json").read_text())
        except (OSError, ValueError) as e:
            raise PolarctlError("polarctl snapshot -o %s wrote no readable metadata.json: %s" % (directory, e)) from None
        if not (directory / "raw.png").is_file():
            raise PolarctlError("polarctl snapshot -o %s wrote no raw.png" % directory)
        return meta

    def lock_exposure(self):
        """Turns ExposureAuto/GainAuto Off where the camera (through polard) has them and reads
        ExposureTime and Gain. Returns {"exposure_us", "gain_db", "auto": {name: state}, "notes": [..]};
        a feature polard does not offer is named in notes (its value then cannot drift through it)."""
        notes = []
        auto = {}
        for name in AUTO_FEATURES:
            try:
                current = self.get_values(name)[name]
            except PolarctlError as e:
                if "UNKNOWN_FEATURE" not in str(e):
                    raise
                auto[name] = "absent"
                notes.append("%s: polard does not offer it for this camera, so it cannot be switched off "
                             "from here; make sure the camera's own auto exposure/gain is off" % name)
                continue
            if current != "Off":
                self.set(name, "Off", "string")
                notes.append("%s was %s, set to Off" % (name, current))
            auto[name] = "Off"
        values = self.get_values("ExposureTime", "Gain")
        return {"exposure_us": float(values["ExposureTime"]), "gain_db": float(values["Gain"]),
                "auto": auto, "notes": notes}

    @staticmethod
    def _json(text, what):
        try:
            return json.loads(text)
        except ValueError as e:
            raise PolarctlError("polarctl %s --json printed something that is not JSON (%s): %r"
                                % (what, e, text[:200])) from None


def frame_at_or_after(frame_id, reference):
    """GigE Vision frame ids compared modulo 65536: a difference in [0, 32768) is at/after."""
    return (int(frame_id) - int(reference)) % 65536 < 32768


MOSAIC_CELLS = {
    # metadata.json's mosaic_phase.top_left -> the 2x2 cell from the top-left pixel, for recorded.parse_phase
    "FILTER_ANGLE_90": "90-45/135-0",
    "FILTER_ANGLE_45": "45-90/0-135",
    "FILTER_ANGLE_135": "135-0/90-45",
    "FILTER_ANGLE_0": "0-135/45-90",
}


def mosaic_cell(meta):
    """The IMX250MZR cell (e.g. "90-45/135-0") of a snapshot's metadata, or PolarctlError."""
    top = meta.get("mosaic_phase", {}).get("top_left", "FILTER_ANGLE_UNSPECIFIED")
    if top not in MOSAIC_CELLS:
        raise PolarctlError("snapshot metadata: mosaic_phase.top_left is %r; accepted: %s"
                            % (top, ", ".join(MOSAIC_CELLS)))
    return MOSAIC_CELLS[top]
