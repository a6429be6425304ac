#!/usr/bin/python3
"""polar-web-bench: what browser viewers of the live page cost polard's pipeline (issue 18).

polar-fake-camera at the demo's settings (scripts/demo.sh, config/demo.conf: 1224x1024 Mono12p
at 10 fps, PFADN on every core, intensity/aolp/dolp as f32) serving pre-rendered frames
(--prerender: rendering does not compete with polard), polard on it with [http] on, and in one
run, side by side, medians over --repeats rounds of --seconds each:

1. 0 viewers against N viewers (default 20), each an HTTP client reading /stream.mjpg as fast
   as it comes (what a browser tab does), and 1 viewer between them (the pictures are encoded
   once for all viewers of a view: 1 against 0 is the encoding's cost, N against 1 the sending's): frames received and published, fps in/out, drops by
   cause (polarctl status deltas), polard's CPU (its process and the camera worker), pictures
   per viewer per second, pictures encoded/sent/skipped, MB/s sent, the ratios N/0 and N/1;
2. a viewer that sends its request and then reads nothing (a tiny receive buffer): when polard
   disconnects it (StatusReply.http.viewers_dropped_slow, after [http] stall_timeout_s once the
   socket buffers are full), and polard's VmRSS before, during and after, twice in a row.

Run it in a private network namespace (the fake camera binds 127.0.0.1:3956):
    unshare -n sh -c 'ip link set lo up && build/bench/polar-web-bench'
Documented in bench/web/README.md. Not a test: it asserts nothing.
"""
import argparse
import http.client
import os
import socket
import statistics
import sys
import tempfile
import threading
import time
import urllib.parse

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(_HERE)), "tests", "browser"))
import live_web  # noqa: E402

DROP_FIELDS = ["incomplete_buffers", "buffer_timeouts", "buffer_underruns", "buffer_errors", "frame_id_gaps",
               "queue_full", "processing_errors", "publish_errors", "rejected_frames", "skipped_frames"]
HTTP_FIELDS = ["pictures_encoded", "pictures_sent", "pictures_skipped", "bytes_sent", "viewers_dropped_slow",
               "viewers_refused"]
SOI = b"\xff\xd8\xff"  # a JPEG's first bytes: one per picture of the multipart stream


class Viewer(threading.Thread):
    """One /stream.mjpg client reading everything as it comes; counts pictures and bytes."""

    def __init__(self, base, path):
        super().__init__(daemon=True)
        u = urllib.parse.urlsplit(base)
        self.host, self.port, self.path = u.hostname, u.port, path
        self.pictures = self.bytes = 0
        self.status = None
        self.error = None
        self.conn = None
        self.stopping = False

    def run(self):
        try:
            self.conn = http.client.HTTPConnection(self.host, self.port, timeout=30)
            self.conn.request("GET", self.path)
            response = self.conn.getresponse()
            self.status = response.status
            tail = b""
            while not self.stopping:
                data = response.read1(262144)
                if not data:
                    self.error = self.error or "the server ended the stream"
                    break
                self.bytes += len(data)
                both = tail + data
                self.pictures += both.count(SOI) - tail.count(SOI)
                tail = both[-2:]
        except (OSError, http.client.HTTPException) as e:
            if not self.stopping:
                self.error = "%s: %s" % (type(e).__name__, e)

    def stop(self):
        self.stopping = True
        try:
            if self.conn and self.conn.sock:
                self.conn.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.join(10)
        if self.conn:
            self.conn.close()


def wait_viewers(bins, control, count, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        st, _ = live_web.status(bins, control)
        if st and live_web.number(st.get("http", {}).get("viewers")) == count:
            return True
        time.sleep(0.3)
    return False


def delta(after, before, path):
    a, b = after, before
    for key in path[:-1]:
        a, b = a.get(key, {}) or {}, b.get(key, {}) or {}
    return live_web.number(a.get(path[-1])) - live_web.number(b.get(path[-1]))


def measure(args, bins, ep, pid, viewers_n):
    """One round with `viewers_n` viewers reading for args.seconds; the figures of the round."""
    viewers = [Viewer(ep.http, "/stream.mjpg?view=" + args.view) for _ in range(viewers_n)]
    for v in viewers:
        v.start()
    try:
        if viewers_n and not wait_viewers(bins, ep.control, viewers_n, 20):
            errors = [v.error or v.status for v in viewers if v.error or v.status != 200]
            print("  (not all %d viewers open after 20 s; %s)" % (viewers_n, errors[:3]))
        time.sleep(2)  # past the streams' first pictures
        s0, _ = live_web.status(bins, ep.control)
        c0, t0, own0 = live_web.cpu_seconds(pid), time.monotonic(), os.times()
        p0 = [v.pictures for v in viewers]
        rss = []
        while True:
            left = args.seconds - (time.monotonic() - t0)
            if left <= 0:
                break
            time.sleep(min(1.0, left))
            rss.append(live_web.rss_kib(pid))
        s1, _ = live_web.status(bins, ep.control)
        c1, t1, own1 = live_web.cpu_seconds(pid), time.monotonic(), os.times()
        p1 = [v.pictures for v in viewers]
    finally:
        for v in viewers:
            v.stop()
    dt = t1 - t0
    r = {"seconds": dt,
         "received": delta(s1, s0, ["frames_received"]), "published": delta(s1, s0, ["frames_published"]),
         "cpu": 100.0 * (c1 - c0) / dt,
         "viewer_cpu": 100.0 * ((own1.user - own0.user) + (own1.system - own0.system)) / dt,
         "rss_mib": max(rss) / 1024.0 if rss else 0.0,
         "per_viewer_fps": statistics.median([(b - a) / dt for a, b in zip(p0, p1)]) if viewers else 0.0,
         "viewer_errors": sum(1 for v in viewers if v.error),
         "viewers_open": live_web.number(s1.get("http", {}).get("viewers")),
         "latency_p99_ms": live_web.number(s1.get("latency", {}).get("p99_ns"), 0) / 1e6}
    r["fps_in"], r["fps_out"] = r["received"] / dt, r["published"] / dt
    for f in DROP_FIELDS:
        r["drop_" + f] = delta(s1, s0, ["drops", f])
    r["drops"] = sum(r["drop_" + f] for f in DROP_FIELDS)
    for f in HTTP_FIELDS:
        r["http_" + f] = delta(s1, s0, ["http", f])
    r["mb_s"] = r["http_bytes_sent"] / dt / 1e6
    return r


def stalled_viewer(args, bins, ep, pid):
    """A viewer that reads nothing: how long until polard drops it, and polard's RSS meanwhile."""
    u = urllib.parse.urlsplit(ep.http)
    # One viewer that reads keeps the view tap making pictures throughout, so "before" already
    # holds the tap's and the encoder's working set and a growth is the stalled viewer's.
    reader = Viewer(ep.http, "/stream.mjpg?view=" + args.view)
    reader.start()
    time.sleep(4)
    st, _ = live_web.status(bins, ep.control)
    dropped0 = live_web.number(st.get("http", {}).get("viewers_dropped_slow"))
    rss_before = live_web.rss_kib(pid)
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    # A small receive buffer, so the stall reaches polard after a picture or two, not after the
    # few MiB of buffers loopback autotuning would otherwise grant.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect((u.hostname, u.port))
    sock.sendall(("GET /stream.mjpg?view=%s HTTP/1.1\r\nHost: %s:%d\r\n\r\n" % (args.view, u.hostname, u.port))
                 .encode())
    t0 = time.monotonic()
    rss, dropped_after = [], None
    deadline = t0 + args.stall_timeout + 60
    while time.monotonic() < deadline:
        time.sleep(0.5)
        rss.append(live_web.rss_kib(pid))
        st, _ = live_web.status(bins, ep.control)
        if st and live_web.number(st.get("http", {}).get("viewers_dropped_slow")) > dropped0:
            dropped_after = time.monotonic() - t0
            break
    # Closed by polard? A read now sees the buffered bytes, then EOF or a reset.
    closed = False
    sock.settimeout(5)
    try:
        while True:
            data = sock.recv(1 << 20)
            if not data:
                closed = True
                break
    except ConnectionResetError:
        closed = True
    except OSError:
        pass
    sock.close()
    time.sleep(1)
    rss_after = live_web.rss_kib(pid)
    reader_ok = reader.error is None and reader.pictures > 0
    reader.stop()
    return {"dropped_after": dropped_after, "closed": closed, "rss_before": rss_before / 1024.0,
            "rss_max": max(rss) / 1024.0 if rss else 0.0, "rss_after": rss_after / 1024.0,
            "reader": "the reading viewer got %d pictures%s" % (
                reader.pictures, "" if reader_ok else " (%s)" % (reader.error or "none"))}


def med(rows, key):
    return statistics.median([r[key] for r in rows])


def main():
    sys.stdout.reconfigure(line_buffering=True)
    build = os.path.join(live_web.SOURCE_DIR, "build")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--build-dir", default=build, help="the CMake build tree (default %(default)s)")
    p.add_argument("--viewers", type=int, default=20, help="viewers of the loaded rounds (default %(default)s)")
    p.add_argument("--seconds", type=float, default=20.0, help="seconds measured per round (default %(default)s)")
    p.add_argument("--repeats", type=int, default=3, help="rounds of 0 and of N viewers (default %(default)s)")
    p.add_argument("--no-one-viewer", dest="one_viewer", action="store_false",
                   help="leave out the rounds with 1 viewer (what the encoding alone costs)")
    p.add_argument("--view", default="composite", help="the view the viewers watch (default %(default)s)")
    p.add_argument("--fps", type=float, default=10.0, help="camera frame rate (demo.conf: %(default)s)")
    p.add_argument("--width", type=int, default=1224)
    p.add_argument("--height", type=int, default=1024)
    p.add_argument("--method", default="pfadn", help="[demosaic] method (demo.conf: %(default)s)")
    p.add_argument("--threads", type=int, default=0, help="[demosaic] threads (demo.conf: 0, every core)")
    p.add_argument("--view-fps", type=float, default=10.0, help="[http] view_fps (default %(default)s)")
    p.add_argument("--view-downscale", type=int, default=0,
                   help="[http] view_downscale (default 0: polard's choice, width <= 1280)")
    p.add_argument("--stall-timeout", type=int, default=5, help="[http] stall_timeout_s (default %(default)s)")
    p.add_argument("--prerender", type=int, default=20, help="frames the camera renders once and replays")
    args = p.parse_args()
    bins = live_web.Binaries(args.build_dir)
    if bins.missing():
        sys.exit("polar-web-bench: not built: %s (cmake --build %s --target polar-web-bench)"
                 % (", ".join(bins.missing()), args.build_dir))
    workdir = tempfile.mkdtemp(prefix="polar-web-bench-")
    serial = "WB%d" % (os.getpid() % 100000)
    print("polar-web-bench: %dx%d Mono12p at %.1f fps, %s on %s threads, [http] view_fps %.1f view_downscale %d, "
          "view %s; %d rounds of %.0f s with 0 and %d viewers" % (
              args.width, args.height, args.fps, args.method, args.threads or "all", args.view_fps,
              args.view_downscale, args.view, args.repeats, args.seconds, args.viewers))
    print("cores: %d, load average at start: %s" % (os.cpu_count(), " ".join("%.2f" % v for v in os.getloadavg())))
    camera = daemon = None
    try:
        camera, why = live_web.start_fake_camera(bins, serial, [
            "--fps", str(args.fps), "--width", str(args.width), "--height", str(args.height), "--pixel-format",
            "Mono12p", "--prerender", str(args.prerender), "--render-threads", "2"])
        if not camera:
            sys.exit(why)
        config = live_web.write_config(os.path.join(workdir, serial + ".conf"), serial, {
            "camera": {"pixel_format": "Mono12p", "frame_rate": args.fps, "lost_after_s": 10},
            "demosaic": {"method": args.method, "threads": args.threads},
            "publish": {"endpoint": "tcp://127.0.0.1:*", "planes": "intensity,aolp,dolp", "dtype": "f32",
                        "preview_downscale": 4},
            "control": {"endpoint": "tcp://127.0.0.1:*"},
            "http": {"endpoint": "127.0.0.1:0", "max_viewers": max(32, args.viewers + 4), "view_fps": args.view_fps,
                     "view_downscale": args.view_downscale, "stall_timeout_s": args.stall_timeout}})
        daemon, ep, why = live_web.start_polard(bins, config)
        if not daemon:
            sys.exit(why)
        if not ep.http:
            sys.exit("polard serves no HTTP endpoint:\n" + daemon.output())
        _, why = live_web.wait_streaming(bins, ep.control, 90)
        if why:
            sys.exit(why + "\n" + daemon.output())
        if not camera.wait_for(r"frames pre-rendered", 600):
            sys.exit("the fake camera never finished pre-rendering:\n" + camera.output())
        time.sleep(3)
        pid = daemon.proc.pid
        print("polard %s on %s, web on %s\n" % (pid, ep.control, ep.http))

        # 1 viewer between them: the pictures are encoded once for every viewer of a view, so what
        # 1 viewer costs against 0 is the encoding, and what N cost against 1 is the sending.
        counts = [0, 1, args.viewers] if args.one_viewer and args.viewers > 1 else [0, args.viewers]
        rounds = {n: [] for n in counts}
        for i in range(args.repeats):
            for n in counts:
                r = measure(args, bins, ep, pid, n)
                rounds[n].append(r)
                print("  round %d, %2d viewers: %.2f fps in, %.2f out, %d drops, polard CPU %.0f%%, "
                      "%.2f pictures/s per viewer, %d viewer errors" % (
                          i + 1, n, r["fps_in"], r["fps_out"], r["drops"], r["cpu"], r["per_viewer_fps"],
                          r["viewer_errors"]))
                wait_viewers(bins, ep.control, 0, 15)

        zero, many = rounds[0], rounds[args.viewers]
        print("\nmedians over %d rounds of %.0f s (drops and counts per round)" % (args.repeats, args.seconds))
        heads = ["%d viewer%s" % (n, "" if n == 1 else "s") for n in counts]
        ratios = ["%d/0" % args.viewers] + (["%d/1" % args.viewers] if 1 in counts else [])
        print("%-34s" % "" + "".join("%12s" % h for h in heads) + "".join("%8s" % r for r in ratios))
        rows = [("frames received", "received", "%.0f"), ("frames published", "published", "%.0f"),
                ("fps in", "fps_in", "%.2f"), ("fps out", "fps_out", "%.2f"), ("drops (all causes)", "drops", "%.0f")]
        every = [r for n in counts for r in rounds[n]]
        rows += [("  drops: " + f, "drop_" + f, "%.0f") for f in DROP_FIELDS if any(r["drop_" + f] for r in every)]
        rows += [("latency p99 ms (status)", "latency_p99_ms", "%.1f"), ("polard CPU % (with camera worker)", "cpu", "%.1f"),
                 ("viewers' CPU % (this bench)", "viewer_cpu", "%.1f"), ("polard VmRSS max MiB", "rss_mib", "%.1f"),
                 ("viewers open (status)", "viewers_open", "%.0f"), ("pictures/s per viewer", "per_viewer_fps", "%.2f"),
                 ("pictures encoded", "http_pictures_encoded", "%.0f"), ("pictures sent", "http_pictures_sent", "%.0f"),
                 ("pictures skipped", "http_pictures_skipped", "%.0f"), ("MB/s sent", "mb_s", "%.2f"),
                 ("viewers dropped slow", "http_viewers_dropped_slow", "%.0f"),
                 ("viewers refused", "http_viewers_refused", "%.0f"), ("viewer errors", "viewer_errors", "%.0f")]

        def ratio(b, a):
            return ("%.2f" % (b / a)) if a else ("-" if not b else "inf")
        for label, key, fmt in rows:
            m = {n: med(rounds[n], key) for n in counts}
            line = "%-34s" % label + "".join("%12s" % (fmt % m[n]) for n in counts) + "%8s" % ratio(m[args.viewers], m[0])
            if 1 in counts:
                line += "%8s" % ratio(m[args.viewers], m[1])
            print(line)
        extra = sum(r["drops"] for r in many) - sum(r["drops"] for r in zero)
        print("verdict: %s" % ("no more drops with %d viewers than with none (%d vs %d in all rounds)" % (
            args.viewers, sum(r["drops"] for r in many), sum(r["drops"] for r in zero)) if extra <= 0 else
            "%d more drops with %d viewers than with none over %d rounds" % (extra, args.viewers, args.repeats)))
        if 1 in counts:
            one = sum(r["drops"] for r in rounds[1])
            print("         %d viewers against 1: %+d drops over %d rounds (the pictures are encoded once for all "
                  "viewers: what 1 costs against 0 is their making, what %d cost against 1 the sending)" % (
                      args.viewers, sum(r["drops"] for r in many) - one, args.repeats, args.viewers))

        print("\nstalled viewer ([http] stall_timeout_s = %d; it sends its request, then reads nothing)"
              % args.stall_timeout)
        for i in range(2):
            s = stalled_viewer(args, bins, ep, pid)
            print("  stall %d: %s, connection %s; polard VmRSS %.1f MiB before, %.1f max during, %.1f after (%+.1f)"
                  % (i + 1, "dropped after %.1f s (viewers_dropped_slow +1)" % s["dropped_after"]
                     if s["dropped_after"] is not None else "NOT dropped within %d s" % (args.stall_timeout + 60),
                     "closed by polard" if s["closed"] else "still open", s["rss_before"], s["rss_max"],
                     s["rss_after"], s["rss_after"] - s["rss_before"]))
            print("           meanwhile %s" % s["reader"])
        st, _ = live_web.status(bins, ep.control)
        print("  StatusReply.http at the end: %s" % {k: v for k, v in (st or {}).get("http", {}).items()
                                                    if k != "endpoint"})
    finally:
        if daemon:
            daemon.close()
        if camera:
            camera.close()
        try:
            for f in os.listdir(workdir):
                os.remove(os.path.join(workdir, f))
            os.rmdir(workdir)
        except OSError:
            pass
    print("\nload average at end: %s" % " ".join("%.2f" % v for v in os.getloadavg()))


if __name__ == "__main__":
    main()
