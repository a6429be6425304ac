"""Fake camera + polard with [http] on, as real processes: the browser test
(tests/browser/live_page_test.py) and polar-web-bench (bench/web/web_bench.py) both start them
this way. The processes are bench/bench_child.py's Child (output collected by a thread, SIGTERM
then SIGKILL on close), so there is one such wrapper in the tree."""
import json
import os
import re
import subprocess
import sys
import time

_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(_ROOT, "bench"))
import bench_child  # noqa: E402
from bench_child import Child  # noqa: E402

SOURCE_DIR = _ROOT


class Binaries:
    """polar-fake-camera, polard and polarctl of one build tree."""

    def __init__(self, build_dir):
        self.build_dir = build_dir
        self.fake_camera = os.path.join(build_dir, "tests", "polar-fake-camera")
        self.polard = os.path.join(build_dir, "daemon", "polard")
        self.polarctl = os.path.join(build_dir, "client", "polarctl")

    def missing(self):
        return [p for p in (self.fake_camera, self.polard, self.polarctl) if not os.access(p, os.X_OK)]


def start_fake_camera(bins, serial, extra=()):
    """polar-fake-camera --serial S plus `extra` (bench_child.start_fake_camera: a busy port is
    retried). Returns (child, None) or (None, why)."""
    return bench_child.start_fake_camera([bins.fake_camera, "--serial", serial] + list(extra))


def write_config(path, serial, sections):
    """A polard config: [camera] serial plus `sections` ({group: {key: value}}, in that order;
    a group named twice is merged)."""
    groups = {"camera": {"serial": serial}}
    for group, keys in sections.items():
        groups.setdefault(group, {}).update(keys)
    with open(path, "w") as f:
        for group, keys in groups.items():
            f.write("[%s]\n" % group)
            for key, value in keys.items():
                f.write("%s = %s\n" % (key, value))
    return path


class Endpoints:
    def __init__(self, publish, control, http):
        self.publish, self.control, self.http = publish, control, http


def start_polard(bins, config, timeout=60):
    """polard --config `config`; its endpoints from the start-up line ("publishing on EP, control
    on EP", and "web on URL" with [http] on; else StatusReply.http.endpoint).
    Returns (child, Endpoints, None) or (None, None, why)."""
    daemon = Child([bins.polard, "--config", config])
    m = daemon.wait_for(r"publishing on (\S+), control on ([^\s,]+)", timeout)
    if not m:
        out = daemon.output()
        daemon.close(5)
        return None, None, "polard did not start:\n" + out
    publish, control = m.group(1).rstrip(","), m.group(2)
    web = daemon.wait_for(r"web on (https?://[^\s,]+)", 2)
    http = web.group(1) if web else None
    if not http:
        st, _ = status(bins, control)
        http = (st or {}).get("http", {}).get("endpoint") or None
    return daemon, Endpoints(publish, control, http), None


def status(bins, control, timeout_ms=3000):
    """`polarctl status --json` as a dict (uint64 fields are strings in proto JSON), or (None, why)."""
    run = subprocess.run([bins.polarctl, "status", "--endpoint", control, "--json", "--timeout", str(timeout_ms)],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout_ms / 1000 + 10)
    if run.returncode != 0:
        return None, "polarctl status failed (%d): %s" % (run.returncode, run.stdout.strip())
    try:
        return json.loads(run.stdout), None
    except ValueError as e:
        return None, "polarctl status --json is not JSON (%s): %s" % (e, run.stdout[:400])


def number(value, default=0):
    """A proto-JSON number (uint64s come as strings; absent means 0)."""
    if value is None:
        return default
    return float(value) if isinstance(value, str) and re.search(r"[.eE]", value) else (
        int(value) if isinstance(value, str) else value)


def state_name(value):
    """CAMERA_STATE_STREAMING, "streaming", "Streaming" -> "STREAMING"."""
    s = str(value or "").strip().upper()
    return s[len("CAMERA_STATE_"):] if s.startswith("CAMERA_STATE_") else s


def wait_streaming(bins, control, timeout):
    """Waits until status says STREAMING; returns (status, None) or (None, why)."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        st, why = status(bins, control)
        if st and state_name(st.get("state")) == "STREAMING" and number(st.get("frames_published")) > 0:
            return st, None
        last = why or "state %s, %s frames published" % (st.get("state"), st.get("frames_published"))
        time.sleep(0.5)
    return None, "never streaming within %.0f s: %s" % (timeout, last)


def _stat_ticks(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15 of proc(5))


def _children(pid):
    out = []
    try:
        for task in os.listdir("/proc/%d/task" % pid):
            with open("/proc/%d/task/%s/children" % (pid, task)) as f:
                out += [int(c) for c in f.read().split()]
    except OSError:
        pass
    return out


def cpu_seconds(pid):
    """CPU seconds (user + system) of `pid` and its live children (polard's camera worker)."""
    ticks = os.sysconf("SC_CLK_TCK")
    total = 0
    for p in [pid] + _children(pid):
        try:
            total += _stat_ticks(p)
        except (OSError, IndexError, ValueError):
            pass
    return total / ticks


def rss_kib(pid):
    """VmRSS of `pid` in KiB (0 if gone)."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0
