#!/usr/bin/python3
"""polar-live-bench: live PFADN throughput as users see it.

Starts polar-fake-camera in replay mode (--prerender: N full-resolution frames rendered once,
then served from memory, so rendering does not take the cores from polard; or --replay FILE: a
polard recording served as the camera's frames, read ahead from the file), polard on it with
PFADN at each thread count and precision asked for, and subscribes with the real subscriber
(client/python/polar_subscriber.py). Prints, per run: published fps, end-to-end latency p50/p99
(host arrival of the camera buffer, FrameHeader.host_timestamp_ns, CLOCK_REALTIME, to the
subscriber holding the decoded planes, same clock, same host), drops per cause and skipped frames
over the measured window (from the headers' cumulative counters), frames published out of order,
messages lost after publishing (sequence gaps), polard's own processing time per frame
(status.processing), and at the end the extrapolation "N cores -> M fps" from the 1- and
2-thread processing times.

Run it in a private network namespace (the fake camera binds 127.0.0.1:3956, one per address):
    unshare -n sh -c 'ip link set lo up && build/bench/polar-live-bench'
Documented in bench/live/README.md. Not a test: it asserts nothing.
"""
import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE, "client", "python"))
sys.path.insert(0, os.path.dirname(HERE))

FRAME_ID_PERIOD = 65535  # GigE Vision 1.x block ids 1..65535 (tests/fake-camera/frame_index.h)


from bench_child import Child  # noqa: E402  (bench/, put on sys.path above)


def percentile(values, q):
    if not values:
        return float("nan")
    v = sorted(values)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def status(control_pb2, endpoint):
    import zmq
    ctx = zmq.Context()
    sock = ctx.socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, 10000)
    try:
        sock.connect(endpoint)
        request = control_pb2.Request(request_id=1, client="polar-live-bench")
        request.status.SetInParent()
        sock.send_multipart([b"", request.SerializeToString()])
        return control_pb2.Reply.FromString(sock.recv_multipart()[-1]).status
    finally:
        sock.close()
        ctx.term()


def run_one(args, threads, precision, overload, serial):
    """One configuration: camera + polard + subscriber; returns a dict of figures or None."""
    from polar_subscriber import Subscriber, load_protos
    frame_pb2, control_pb2 = load_protos(args.proto_python)
    if args.replay:
        # The recording fixes the size and format; the rate is the recorded one unless --fps.
        argv = [args.fake_camera, "--serial", serial, "--replay", args.replay]
        if args.fps is not None:
            argv += ["--fps", str(args.fps)]
    else:
        argv = [args.fake_camera, "--serial", serial, "--fps", str(args.fps), "--width", str(args.width),
                "--height", str(args.height), "--pixel-format", args.pixel_format, "--prerender",
                str(args.prerender), "--render-threads", "2"]
    camera = Child(argv)
    daemon = None
    workdir = tempfile.mkdtemp(prefix="polar-live-bench-")
    try:
        if not camera.wait_for(r"polar-fake-camera: serving", 30):
            print("  fake camera did not start:\n" + camera.output())
            return None
        camera_rate = args.fps
        if args.replay:
            m = camera.wait_for(r"replaying .* at ([0-9.]+) fps", 1)
            camera_rate = float(m.group(1)) if m else float("nan")
        config = os.path.join(workdir, serial + ".conf")
        with open(config, "w") as f:
            f.write("[camera]\nserial = %s\nlost_after_s = 10\n"
                    "[demosaic]\nmethod = pfadn\nthreads = %d\nprecision = %s\noverload = %s\n%s"
                    "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = %s\ndtype = %s\n"
                    "[control]\nendpoint = tcp://127.0.0.1:*\n"
                    % (serial, threads, precision, overload, "".join(l + "\n" for l in args.demosaic_line),
                       args.planes, args.dtype))
        daemon = Child([args.polard, "--config", config])
        m = daemon.wait_for(r"publishing on (\S+), control on ([^\s,]+)", 60)
        if not m:
            print("  polard did not start:\n" + daemon.output())
            return None
        publish, control = m.group(1), m.group(2)
        # Measure once the camera only copies frames (all N rendered; a replay reads ahead from
        # the start) and the warm-up is over.
        if not args.replay and not camera.wait_for(r"frames pre-rendered", 120):
            print("  the fake camera never finished pre-rendering:\n" + camera.output())
            return None
        sub = Subscriber(publish, serial, timeout=30, proto_python=args.proto_python)
        try:
            deadline = time.monotonic() + args.warm_up
            while time.monotonic() < deadline:
                sub.receive()
            records = []
            st0, t0 = status(control_pb2, control), time.monotonic()
            deadline = time.monotonic() + args.seconds
            while time.monotonic() < deadline:
                header, _planes = sub.receive()
                records.append((time.time_ns(), header))
            lost_after_publishing = sub.lost
        finally:
            sub.close()
        st, t1 = status(control_pb2, control), time.monotonic()
        camera_fps = (st.frames_received - st0.frames_received) / (t1 - t0)
    finally:
        if daemon:
            daemon.close()
        camera.close()
        for name in os.listdir(workdir):
            os.unlink(os.path.join(workdir, name))
        os.rmdir(workdir)

    if len(records) < 2:
        print("  fewer than 2 frames in the window")
        return None
    latencies = [(t - h.host_timestamp_ns) / 1e6 for t, h in records]
    span = (records[-1][0] - records[0][0]) / 1e9
    out_of_order = 0
    last = None
    for _, h in records:
        if last is not None:
            delta = (h.frame_id - last) % FRAME_ID_PERIOD
            if delta == 0 or delta > FRAME_ID_PERIOD // 2:
                out_of_order += 1
        last = h.frame_id
    first_drops, last_drops = records[0][1].drops, records[-1][1].drops
    drops = {f.name: getattr(last_drops, f.name) - getattr(first_drops, f.name)
             for f in frame_pb2.DropCounters.DESCRIPTOR.fields}
    return {
        "threads": threads, "precision": precision, "overload": overload,
        "frames": len(records), "fps": (len(records) - 1) / span if span > 0 else float("nan"),
        "camera_fps": camera_fps, "camera_rate": camera_rate,
        "p50": percentile(latencies, 0.5), "p99": percentile(latencies, 0.99), "max": max(latencies),
        "drops": drops, "out_of_order": out_of_order, "lost_after_publishing": lost_after_publishing,
        "processing_p50": st.processing.p50_ns / 1e6, "processing_p99": st.processing.p99_ns / 1e6,
        "tier": records[-1][1].demosaic.kernel_tier, "header_precision": records[-1][1].demosaic.precision,
    }


def print_result(r, camera_fps):
    d = r["drops"]
    skipped = d.pop("skipped_frames", 0)
    causes = ", ".join("%s %d" % (k, v) for k, v in d.items())
    period = 1000.0 / camera_fps
    print("  camera delivered %.2f fps to polard (status frames_received over the window)" % r["camera_fps"])
    print("  published %.2f fps over %d frames; latency p50 %.0f ms, p99 %.0f ms, max %.0f ms "
          "(bound: processing p99 + 2 camera periods = %.0f ms)"
          % (r["fps"], r["frames"], r["p50"], r["p99"], r["max"], r["processing_p99"] + 2 * period))
    print("  polard processing p50 %.0f ms, p99 %.0f ms per frame (%s kernels, header precision %s)"
          % (r["processing_p50"], r["processing_p99"], r["tier"], r["header_precision"] or "?"))
    print("  skipped %d; out of order %d; lost after publishing %d; drops: %s"
          % (skipped, r["out_of_order"], r["lost_after_publishing"], causes))


def main():
    build = os.environ.get("POLAR_BUILD_DIR", os.path.join(SOURCE, "build"))
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--build-dir", default=build, help="the CMake build tree (default %(default)s)")
    p.add_argument("--threads", default="1,2", help="polard worker threads to run, comma-separated (default 1,2)")
    p.add_argument("--precisions", default="fp32", help="[demosaic] precision values, comma-separated (fp32, bf16)")
    p.add_argument("--overload", default="latest", help="[demosaic] overload values, comma-separated (latest, queue)")
    p.add_argument("--fps", type=float, default=None,
                   help="camera frame rate (default 5; with --replay the recorded rate)")
    p.add_argument("--width", type=int, default=2448)
    p.add_argument("--height", type=int, default=2048)
    p.add_argument("--pixel-format", default="Mono12p")
    p.add_argument("--prerender", type=int, default=8, help="frames the camera renders once and replays")
    p.add_argument("--replay", metavar="FILE", default=None,
                   help="serve a polard recording (REC.h5) instead of rendered frames: its size, format and "
                        "rate (polar-fake-camera --replay; tests/fake-camera/README.md)")
    p.add_argument("--planes", default="intensity", help="[publish] planes (default %(default)s)")
    p.add_argument("--dtype", default="f32", help="[publish] dtype (default %(default)s)")
    p.add_argument("--warm-up", type=float, default=5.0, help="seconds received before measuring")
    p.add_argument("--seconds", type=float, default=20.0, help="seconds measured per run")
    p.add_argument("--demosaic-line", action="append", default=[],
                   help="an extra [demosaic] line, e.g. 'tile = 256' (repeatable)")
    args = p.parse_args()
    if args.replay:
        given = [o for o in ("--width", "--height", "--pixel-format", "--prerender") if o in sys.argv[1:]]
        if given:
            p.error("%s: a replay serves the recording's size and format (leave them out)" % ", ".join(given))
        if not os.path.isfile(args.replay):
            p.error("--replay %s: no such file" % args.replay)
    elif args.fps is None:
        args.fps = 5.0
    args.fake_camera = os.path.join(args.build_dir, "tests", "polar-fake-camera")
    args.polard = os.path.join(args.build_dir, "daemon", "polard")
    args.proto_python = os.path.join(args.build_dir, "proto", "python")
    for path in (args.fake_camera, args.polard):
        if not os.access(path, os.X_OK):
            sys.exit("polar-live-bench: %s is not built (cmake --build %s)" % (path, args.build_dir))

    if args.replay:
        print("polar-live-bench: fake camera replaying %s at %s, PFADN, planes %s %s; %d cores here"
              % (args.replay, "%g fps" % args.fps if args.fps else "the recorded rate", args.planes, args.dtype,
                 os.cpu_count()))
    else:
        print("polar-live-bench: fake camera %dx%d %s at %g fps (%d frames replayed), PFADN, planes %s %s; "
              "%d cores here" % (args.width, args.height, args.pixel_format, args.fps, args.prerender, args.planes,
                                  args.dtype, os.cpu_count()))
    print("latency = subscriber receipt (planes decoded) - FrameHeader.host_timestamp_ns (buffer arrival "
          "on the host), both CLOCK_REALTIME on this host")
    results = []
    n = 0
    for overload in args.overload.split(","):
        for precision in args.precisions.split(","):
            for threads in [int(t) for t in args.threads.split(",")]:
                n += 1
                serial = "LB%d-%d" % (os.getpid() % 100000, n)
                print("\nthreads %d, precision %s, overload %s" % (threads, precision, overload))
                sys.stdout.flush()
                r = run_one(args, threads, precision, overload, serial)
                if r:
                    print_result(r, r["camera_rate"])
                    results.append(r)
                sys.stdout.flush()

    # Amdahl fit of the processing time per frame: T(n) = T1 * (s + (1 - s) / n) through the
    # 1- and 2-thread figures of each precision (same overload policy, the first given).
    print()
    first_overload = args.overload.split(",")[0]
    for precision in args.precisions.split(","):
        by_threads = {r["threads"]: r for r in results
                      if r["precision"] == precision and r["overload"] == first_overload}
        if 1 not in by_threads or 2 not in by_threads:
            continue
        t1, t2 = by_threads[1]["processing_p50"], by_threads[2]["processing_p50"]
        s = min(1.0, max(0.0, 2 * t2 / t1 - 1))
        print("%s (overload %s): processing p50 1 thread %.0f ms/frame, 2 threads %.0f ms/frame (x%.2f; "
              "serial fraction %.2f); published %.2f and %.2f fps"
              % (precision, first_overload, t1, t2, t1 / t2, s, by_threads[1]["fps"], by_threads[2]["fps"]))
        if t2 >= t1:
            print("  2 threads were not faster than 1 here (other load on the cores?): no extrapolation")
            continue
        for cores in (1, 2, 4, 8, 16):
            tn = t1 * (s + (1 - s) / cores)
            print("  %2d cores -> %.1f fps (PFADN alone, compute-bound; capped by the camera rate in practice)"
                  % (cores, 1000.0 / tn))


if __name__ == "__main__":
    main()
