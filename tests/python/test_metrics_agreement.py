#!/usr/bin/python3
"""/metrics of a real polard agrees with `polarctl status --json` (issue 18).

polar-fake-camera and polard with [http] on an ephemeral port, as real processes. Each
check reads the status, then /metrics, then the status again: a counter in /metrics lies
between the two statuses' values (it may have moved in between), a figure that does not
move while streaming is equal. The text is parsed by Prometheus' own Python parser
(python3-prometheus-client). A recording polard makes itself (record --on-daemon) shows in
/metrics as in status. Then the camera goes away: /metrics says lost, /healthz 503.

Run by CTest (tests/python/CMakeLists.txt) as /usr/bin/python3 with POLAR_BUILD_DIR set;
by hand: POLAR_BUILD_DIR=build /usr/bin/python3 tests/python/test_metrics_agreement.py
(in a private network namespace, as CTest runs it: unshare -n sh -c 'ip link set lo up &&
...'). Exit status 0 passed, 1 failed, 77 (CTest's skip code) when it cannot run here."""
import importlib.util
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO / "bench"))
from bench_child import Child, start_fake_camera  # noqa: E402  (the one child-process wrapper of the benches and tests)
BUILD = Path(os.environ.get("POLAR_BUILD_DIR", REPO / "build"))
SKIP = 77
BINARIES = ("tests/polar-fake-camera", "daemon/polard", "client/polarctl")
CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"  # web/metrics_text.h
DASHBOARD = REPO / "contrib/grafana/polard-dashboard.json"


def missing_prerequisites():
    if importlib.util.find_spec("prometheus_client") is None:
        return "prometheus_client not importable by %s (Debian: python3-prometheus-client)" % sys.executable
    for b in BINARIES:
        if not (BUILD / b).is_file():
            return "%s is not built (POLAR_BUILD_DIR=%s)" % (b, BUILD)
    return None


def as_int(message, key):
    """A uint64 of the status JSON (protobuf writes them as strings; 0 is left out)."""
    return int(message.get(key, 0))


def as_float(message, key):
    return float(message.get(key, 0.0))


class MetricsAgreementTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="polar-metrics-test-")
        cls.serial = "PM%d" % (os.getpid() % 100000)
        cls.processes = []
        try:
            cls.camera = cls.start_camera()
            cls.start_daemon()
        except Exception:
            cls.tearDownClass()
            raise

    @classmethod
    def tearDownClass(cls):
        for p in reversed(cls.processes):
            p.close()
        cls.tmp.cleanup()

    @classmethod
    def start_camera(cls):
        argv = [str(BUILD / "tests/polar-fake-camera"), "--serial", cls.serial, "--fps", "10",
                "--width", "320", "--height", "256", "--pixel-format", "Mono12p"]
        cam, why = start_fake_camera(argv)
        if not cam:
            raise RuntimeError(why)
        cls.processes.append(cam)
        return cam

    @classmethod
    def start_daemon(cls):
        config = Path(cls.tmp.name) / (cls.serial + ".conf")
        config.write_text("[camera]\nserial = %s\nlost_after_s = 1\n[demosaic]\nmethod = bilinear\nthreads = 2\n"
                          "[publish]\nendpoint = tcp://127.0.0.1:*\n"
                          "[control]\nendpoint = tcp://127.0.0.1:*\n"
                          "[record]\ndirectory = %s\n"
                          "[http]\nendpoint = 127.0.0.1:0\n" % (cls.serial, cls.tmp.name))
        cls.daemon = Child([str(BUILD / "daemon/polard"), "--config", str(config)])
        cls.processes.append(cls.daemon)
        control = cls.daemon.wait_for(r"control on ([^\s,]+)", 30)
        web = cls.daemon.wait_for(r"web on ([^\s,]+)", 30)
        if not control or not web:
            raise RuntimeError("polard did not say 'control on EP' and 'web on URL':\n" + cls.daemon.output())
        cls.control = control.group(1)
        cls.web = web.group(1)
        if not cls.daemon.wait_for("streaming", 30):
            raise RuntimeError("polard did not start streaming:\n" + cls.daemon.output())
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if as_int(cls.status(), "frames_published") >= 5:
                return
            time.sleep(0.2)
        raise RuntimeError("polard published fewer than 5 frames in 30 s:\n" + cls.daemon.output())

    @classmethod
    def status(cls):
        r = subprocess.run([str(BUILD / "client/polarctl"), "status", "--json", "--endpoint", cls.control],
                           capture_output=True, text=True, timeout=20)
        if r.returncode != 0:
            raise RuntimeError("polarctl status failed (%d): %s" % (r.returncode, r.stderr))
        return json.loads(r.stdout)

    def get(self, path):
        """(status code, content type, body) of GET web + path."""
        try:
            with urllib.request.urlopen(self.web + path, timeout=10) as r:
                return r.status, r.headers.get("Content-Type"), r.read().decode()
        except urllib.error.HTTPError as e:
            return e.code, e.headers.get("Content-Type"), e.read().decode()

    def scrape(self):
        """status before, the parsed /metrics, status after."""
        from prometheus_client.parser import text_string_to_metric_families
        before = self.status()
        code, content_type, text = self.get("/metrics")
        after = self.status()
        self.assertEqual(code, 200, text)
        self.assertEqual(content_type, CONTENT_TYPE)
        families = list(text_string_to_metric_families(text))
        return before, {f.name: f for f in families}, after, text

    @staticmethod
    def value(family, **labels):
        found = [s for s in family.samples if all(s.labels.get(k) == v for k, v in labels.items())]
        assert len(found) == 1, "%s%s: %d samples" % (family.name, labels, len(found))
        return found[0].value

    def assert_between(self, name, got, low, high):
        self.assertLessEqual(low, got, "%s: /metrics %s, status before %s" % (name, got, low))
        self.assertLessEqual(got, high, "%s: /metrics %s, status after %s" % (name, got, high))

    def test_1_structure(self):
        before, families, after, text = self.scrape()
        names = [f.name for f in families.values()]
        self.assertEqual(len(names), text.count("# TYPE "), "a family split or repeated")
        for f in families.values():
            self.assertNotEqual(f.type, "untyped", f.name)
            self.assertTrue(f.name.startswith("polard_"), f.name)
            for s in f.samples:
                self.assertEqual(s.labels.get("camera_serial"), self.serial, s.name)
                if f.type == "counter":
                    self.assertTrue(s.name.endswith("_total"), s.name)

    def test_2_counters_agree_with_status(self):
        before, m, after, _ = self.scrape()
        pairs = [("frames_received", "polard_frames_received"), ("frames_published", "polard_frames_published"),
                 ("reconnects", "polard_camera_reconnects"), ("worker_crashes", "polard_worker_crashes"),
                 ("worker_restarts", "polard_worker_restarts")]
        for key, family in pairs:
            self.assert_between(key, self.value(m[family]), as_int(before, key), as_int(after, key))
        self.assertGreaterEqual(self.value(m["polard_frames_published"]), 5)
        # Every DropCounters field, those left out of the JSON (0) too.
        causes = {s.labels["cause"]: s.value for s in m["polard_frames_dropped"].samples}
        drop_fields = self.drop_fields()
        if drop_fields is not None:
            self.assertEqual(sorted(causes), sorted(drop_fields))
        for cause, got in causes.items():
            self.assert_between("drops." + cause, got, as_int(before.get("drops", {}), cause),
                                as_int(after.get("drops", {}), cause))
        for key in ("requests", "errors", "busy", "timeouts", "snapshots"):
            self.assert_between("control." + key, self.value(m["polard_control_" + key]),
                                as_int(before.get("control", {}), key), as_int(after.get("control", {}), key))
        sec_b, sec_a = before.get("security", {}), after.get("security", {})
        self.assert_between("security.requests_denied", self.value(m["polard_requests_denied"]),
                            as_int(sec_b, "requests_denied"), as_int(sec_a, "requests_denied"))
        self.assert_between("security.handshakes_failed", self.value(m["polard_handshakes_failed"]),
                            as_int(sec_b, "handshakes_failed"), as_int(sec_a, "handshakes_failed"))
        self.assertEqual(self.value(m["polard_subscribers"]), len(sec_b.get("subscribers", [])))
        http_b, http_a = before.get("http", {}), after.get("http", {})
        self.assertTrue(http_b, "StatusReply.http is not set while [http] is on")
        for key, family in (("requests", "polard_http_requests"), ("viewers_total", "polard_http_viewers_opened"),
                            ("requests_denied", "polard_http_requests_denied"),
                            ("requests_rejected", "polard_http_requests_rejected"),
                            ("bytes_sent", "polard_http_response_bytes")):
            self.assert_between("http." + key, self.value(m[family]), as_int(http_b, key), as_int(http_a, key))
        self.assertGreaterEqual(self.value(m["polard_http_requests"]), 1, "this /metrics request is counted")
        self.assertEqual(self.value(m["polard_http_max_viewers"]), as_int(http_b, "max_viewers"))
        self.assertEqual(self.value(m["polard_http_viewers"]), as_int(http_b, "viewers"))

    def test_3_histograms_agree_with_status(self):
        before, m, after, _ = self.scrape()
        for key, family in (("latency", "polard_frame_latency_seconds"), ("processing", "polard_processing_seconds")):
            b, a = before[key], after[key]
            self.assertEqual(m[family].type, "histogram")
            buckets = [s for s in m[family].samples if s.name == family + "_bucket"]
            bounds = [float(x) / 1000.0 for x in b["bucket_upper_ms"]]
            self.assertEqual(len(bounds), 12, key)
            self.assertEqual([float(s.labels["le"]) for s in buckets], bounds + [float("inf")])
            for i, s in enumerate(buckets[:-1]):
                self.assert_between("%s bucket le=%s" % (key, s.labels["le"]), s.value,
                                    int(b["bucket_counts"][i]), int(a["bucket_counts"][i]))
            count = self.value(m[family], le="+Inf")
            self.assert_between(key + ".count", count, as_int(b, "count"), as_int(a, "count"))
            self.assertEqual([s.value for s in m[family].samples if s.name == family + "_count"], [count])
            total = [s.value for s in m[family].samples if s.name == family + "_sum"][0]
            self.assert_between(key + ".sum", total, as_int(b, "sum_ns") / 1e9 - 1e-9, as_int(a, "sum_ns") / 1e9 + 1e-9)
            self.assertGreater(count, 0, key)

    def test_4_gauges_and_info_agree_with_status(self):
        before, m, after, _ = self.scrape()
        self.assertEqual(before["state"], "CAMERA_STATE_STREAMING")
        self.assertEqual(self.value(m["polard_camera_state"], state="streaming"), 1)
        self.assertEqual(sum(s.value for s in m["polard_camera_state"].samples), 1)
        self.assertEqual(self.value(m["polard_queue_capacity"]), as_int(before, "queue_capacity"))
        self.assertLessEqual(self.value(m["polard_queue_depth"]), as_int(before, "queue_capacity"))
        self.assert_between("uptime_s", self.value(m["polard_uptime_seconds"]), as_float(before, "uptime_s"),
                            as_float(after, "uptime_s"))
        self.assertGreater(self.value(m["polard_fps_in"]), 0)
        info = m["polard_build_info"].samples[0].labels
        d = before["demosaic"]
        self.assertEqual(info["version"], before["daemon_version"])
        self.assertEqual(info["method"], d["method"])
        self.assertEqual(info["kernel_tier"], d["kernel_tier"])
        self.assertEqual(info["precision"], d.get("precision", ""))
        self.assertEqual(info["overload"], before["overload"])
        self.assertEqual(self.value(m["polard_demosaic_threads"]), d["threads"])
        cam = m["polard_camera_info"].samples[0].labels
        self.assertEqual(cam["vendor"], before["camera"].get("vendor", ""))
        self.assertEqual(cam["model"], before["camera"].get("model", ""))
        self.assertEqual("polard_camera_temperature_celsius" in m, "camera_temperature_c" in before)
        if "camera_temperature_c" in before:
            self.assertAlmostEqual(self.value(m["polard_camera_temperature_celsius"]),
                                   before["camera_temperature_c"], delta=5)
        self.assertEqual(m["polard_http_info"].samples[0].labels["endpoint"], self.web)

    def test_5_dashboard_names_exist(self):
        dashboard = json.loads(DASHBOARD.read_text())
        _, m, _, text = self.scrape()
        samples = {s.name for f in m.values() for s in f.samples}
        used = set(re.findall(r"polard_[a-z0-9_]*[a-z0-9]", json.dumps(dashboard)))
        optional = {"polard_camera_temperature_celsius"}  # a camera without DeviceTemperature has none
        self.assertTrue(used)
        self.assertEqual(sorted(used - samples - optional), [], "the dashboard uses names /metrics lacks")

    def test_6_healthz_while_streaming(self):
        code, content_type, body = self.get("/healthz")
        self.assertEqual(code, 200, body)
        self.assertIn("streaming since", body)
        self.assertEqual(body.strip().count("\n"), 0, "one line")

    def test_7_recording_agrees_with_status(self):
        r = subprocess.run([str(BUILD / "client/polarctl"), "record", "--on-daemon", "metrics.h5", "--frames", "5",
                            "--endpoint", self.control], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        deadline = time.monotonic() + 30
        while self.status().get("recording", {}).get("active") and time.monotonic() < deadline:
            time.sleep(0.2)
        before, m, after, _ = self.scrape()
        rec = before["recording"]
        self.assertFalse(rec.get("active", False), "the recording did not end in 30 s")
        self.assertEqual(self.value(m["polard_recording_active"]), 0)
        # An ended recording's figures do not move: equal.
        for key, family in (("frames_written", "polard_recording_frames_written"),
                            ("frames_lost", "polard_recording_frames_lost"),
                            ("bytes_written", "polard_recording_written_bytes"),
                            ("queue_capacity", "polard_recording_queue_capacity")):
            self.assertEqual(self.value(m[family]), as_int(rec, key), key)
        self.assertEqual(self.value(m["polard_recording_frames_written"]), 5)
        self.assertAlmostEqual(self.value(m["polard_recording_duration_seconds"]), as_float(rec, "seconds"))
        self.assertAlmostEqual(self.value(m["polard_recording_write_median_seconds"]), as_float(rec, "write_ms_p50") / 1e3)

    def test_8_camera_gone(self):
        self.camera.close()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if self.status()["state"] in ("CAMERA_STATE_LOST", "CAMERA_STATE_REOPENING"):
                break
            time.sleep(0.2)
        else:
            self.fail("polard did not lose the camera in 30 s")
        before, m, after, _ = self.scrape()
        state = {s.labels["state"]: s.value for s in m["polard_camera_state"].samples}
        self.assertEqual(state["streaming"], 0)
        self.assertEqual(state["lost"] + state["reopening"], 1, state)
        code, _, body = self.get("/healthz")
        self.assertEqual(code, 503, body)
        self.assertRegex(body, r"camera %s (lost|being reopened) since" % self.serial)

    @staticmethod
    def drop_fields():
        """DropCounters' field names from the generated Python module, if the build has one."""
        proto_dir = os.environ.get("POLAR_PROTO_PYTHON_DIR", str(BUILD / "proto/python"))
        if not Path(proto_dir, "polar/v1/frame_pb2.py").is_file():
            return None
        sys.path.insert(0, proto_dir)
        try:
            from polar.v1 import frame_pb2
        except ImportError:
            return None
        return [f.name for f in frame_pb2.DropCounters.DESCRIPTOR.fields]


if __name__ == "__main__":
    reason = missing_prerequisites()
    if reason:
        print("SKIPPED: " + reason)
        sys.exit(SKIP)
    result = unittest.main(exit=False, verbosity=2).result
    sys.exit(0 if result.wasSuccessful() else 1)
