#!/usr/bin/python3
"""polar-record-bench: recording at sensor rate into HDF5, as users run it.

Two parts, printed side by side in one run:
1. the writer's ceiling (build/bench/polar-record-writer-bench): full-resolution frames appended
   with RecordingWriter as fast as it goes, per compression; append ms p50/p99, MB/s, ratio, the
   frame rate the writer sustains on this machine and disk;
2. live: polar-fake-camera in replay mode (--prerender: the frames are rendered once and served
   from memory, so rendering does not compete with the recorder) at --fps, polard on it, and
   polard's own recorder (polarctl record --on-daemon NAME --seconds S --compression C) for each
   compression; frames written and lost (by cause, from the file: polarctl info --json), MB/s
   into the file, write ms p50 (polard's status), the file's ratio, and whether it kept up. When
   frames are lost, the writer's ceiling from part 1 is the disk/CPU-bound limit.

Run it in a private network namespace (the fake camera binds 127.0.0.1:3956):
    unshare -n sh -c 'ip link set lo up && build/bench/polar-record-bench'
Uncompressed, 60 s at 24 fps is a 14 GB file: each is deleted after it is measured (--keep).
Documented in bench/record/README.md. Not a test: it asserts nothing.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bench_child import Child  # noqa: E402


FINAL = re.compile(r"polard recorded (\S+): (\d+) frames written, (\d+) lost, ([\d.]+) s, writer queue (\d+)/(\d+), "
                   r"([\d.]+) ms/frame \(ended: (\w+)\)")


def live_run(args, control, workdir, compression):
    name = "bench-%s.h5" % re.sub(r"[^A-Za-z0-9]", "-", compression)
    path = os.path.join(workdir, name)
    run = subprocess.run([args.polarctl, "record", "--endpoint", control, "--on-daemon", name, "--seconds",
                          str(args.seconds), "--compression", compression],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=args.seconds * 4 + 120)
    m = FINAL.search(run.stdout)
    if run.returncode != 0 or not m:
        print("  %s: polarctl record --on-daemon failed (%d):\n%s" % (compression, run.returncode, run.stdout))
        return None
    info = subprocess.run([args.polarctl, "info", "--json", path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True)
    try:
        summary = json.loads(info.stdout)
    except ValueError:
        print("  polarctl info failed:\n" + info.stdout)
        return None
    if not args.keep:
        os.remove(path)
    return {"written": int(m.group(2)), "lost": int(m.group(3)), "seconds": float(m.group(4)),
            "p50": float(m.group(7)), "ended": m.group(8), "info": summary}


def main():
    sys.stdout.reconfigure(line_buffering=True)
    build = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "build")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--build-dir", default=build, help="the CMake build tree (default %(default)s)")
    p.add_argument("--fps", type=float, default=24.0, help="camera frame rate (default %(default)s)")
    p.add_argument("--seconds", type=float, default=60.0, help="seconds recorded per compression (default %(default)s)")
    p.add_argument("--width", type=int, default=2448)
    p.add_argument("--height", type=int, default=2048)
    p.add_argument("--prerender", type=int, default=24, help="frames the camera renders once and replays")
    p.add_argument("--compressions", default="none,shuffle-deflate:1,deflate:1",
                   help="comma-separated (default %(default)s)")
    p.add_argument("--queue", type=int, default=32, help="[record] queue_frames (default %(default)s)")
    p.add_argument("--method", default="superpixel",
                   help="polard's [demosaic] method beside the recorder, 1 thread (default %(default)s)")
    p.add_argument("--packet-size", type=int, default=0,
                   help="[camera] packet_size (default 0: negotiated, 1400 on loopback; the fake camera takes up to 16404)")
    p.add_argument("--writer-frames", type=int, default=48, help="frames per run of the writer bench (0: skip it)")
    p.add_argument("--dir", default=None, help="where the recordings go (default: a new directory in $TMPDIR)")
    p.add_argument("--keep", action="store_true", help="keep the recordings")
    args = p.parse_args()
    args.fake_camera = os.path.join(args.build_dir, "tests", "polar-fake-camera")
    args.polard = os.path.join(args.build_dir, "daemon", "polard")
    args.polarctl = os.path.join(args.build_dir, "client", "polarctl")
    args.writer_bench = os.path.join(args.build_dir, "bench", "polar-record-writer-bench")
    for path in (args.fake_camera, args.polard, args.polarctl, args.writer_bench):
        if not os.path.exists(path):
            sys.exit("polar-record-bench: %s is not built (cmake --build %s --target polar-record-bench)"
                     % (path, args.build_dir))
    compressions = [c for c in args.compressions.split(",") if c]
    workdir = os.path.realpath(args.dir or tempfile.mkdtemp(prefix="polar-record-bench-"))
    os.makedirs(workdir, exist_ok=True)
    mb_frame = args.width * args.height * 2 / 1e6
    print("polar-record-bench: %dx%d Mono12p at %.1f fps for %.0f s (%.1f MB/s of sensor codes), files in %s"
          % (args.width, args.height, args.fps, args.seconds, mb_frame * args.fps, workdir))
    print("load average at start: %s\n" % " ".join("%.2f" % v for v in os.getloadavg()))

    ceiling = {}
    if args.writer_frames > 0:
        print("1. the writer alone (polar-record-writer-bench --frames %d)" % args.writer_frames)
        out = subprocess.run([args.writer_bench, "--frames", str(args.writer_frames), "--width", str(args.width),
                              "--height", str(args.height), "--fps", str(args.fps), "--dir", workdir,
                              "--compression", ",".join(compressions)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
        print(out)
        for line in out.splitlines():
            f = line.split()
            # The FrameRecorder row ("C xN", what polard's recorder runs) wins over the one-thread one.
            if len(f) >= 8 and f[0] == "clean" and f[2].startswith("x"):
                ceiling[f[1]] = float(f[7])
            elif len(f) >= 7 and f[0] == "clean" and f[1] not in ceiling:
                ceiling[f[1]] = float(f[6])

    serial = "RB%d" % os.getpid()
    camera = Child([args.fake_camera, "--serial", serial, "--fps", str(args.fps), "--width", str(args.width),
                    "--height", str(args.height), "--pixel-format", "Mono12p", "--prerender", str(args.prerender),
                    "--render-threads", "2"])
    daemon = None
    rows = []
    try:
        if not camera.wait_for(r"polar-fake-camera: serving", 30):
            sys.exit("fake camera did not start:\n" + camera.output())
        config = os.path.join(workdir, serial + ".conf")
        with open(config, "w") as f:
            # Light processing beside the recorder (superpixel by default, the lightest method), so
            # the recorder is what is measured; --method shows what a heavier one takes from it.
            f.write("[camera]\nserial = %s\nlost_after_s = 10\npacket_size = %d\n"
                    "[demosaic]\nmethod = %s\nthreads = 1\noverload = latest\n"
                    "[publish]\nendpoint = tcp://127.0.0.1:*\nplanes = intensity\n"
                    "[control]\nendpoint = tcp://127.0.0.1:*\n"
                    "[record]\ndirectory = %s\nqueue_frames = %d\n" % (serial, args.packet_size, args.method, workdir, args.queue))
        daemon = Child([args.polard, "--config", config])
        m = daemon.wait_for(r"publishing on (\S+), control on ([^\s,]+)", 60)
        if not m:
            sys.exit("polard did not start:\n" + daemon.output())
        control = m.group(2)
        if not daemon.wait_for(r"streaming", 60):
            sys.exit("polard's camera never streamed:\n" + daemon.output())
        # The camera renders its frames once streaming starts; measure once it only copies them.
        if not camera.wait_for(r"frames pre-rendered", 900):
            sys.exit("the fake camera never finished pre-rendering:\n" + camera.output())
        time.sleep(2)
        print("2. live: polard's own recorder (polarctl record --on-daemon NAME --seconds %.0f --compression C), "
              "polard demosaicing with %s on 1 thread beside it" % (args.seconds, args.method))
        for c in compressions:
            r = live_run(args, control, workdir, c)
            if r:
                rows.append((c, r))
    finally:
        if daemon:
            daemon.close()
        camera.close()
        if not args.keep and not args.dir:
            shutil.rmtree(workdir, ignore_errors=True)

    print("\n(fps and MB/s over the recording's span, from its first frame to the end of the writer's drain)")
    print("%-20s %8s %6s %10s %10s %8s %8s %8s %7s %s" % ("compression", "written", "lost", "queue_full",
                                                         "seq_gap", "fps", "MB/s", "ms p50", "ratio", "verdict"))
    for c, r in rows:
        info = r["info"]
        by = info.get("lost_by_cause", {})
        duration = max(r["seconds"], 1e-9)
        expected = args.fps * args.seconds
        queue_full = by.get("writer_queue_full", 0)
        if queue_full == 0:
            verdict = "the writer kept up (0 lost to its queue)"
        else:
            verdict = "writer loses %.0f%%: disk/CPU-bound at ~%s fps (writer alone)" % (
                100.0 * queue_full / max(r["lost"] + r["written"], 1),
                "%.1f" % ceiling[info["compression"]] if info["compression"] in ceiling else "?")
        print("%-20s %8d %6d %10d %10d %8.2f %8.0f %8.1f %7.2f %s" % (
            info["compression"], r["written"], r["lost"], queue_full, by.get("sequence_gap", 0),
            info["fps"], r["written"] * mb_frame / duration, r["p50"], info["ratio"], verdict))
        if r["written"] + r["lost"] < 0.95 * expected:
            print("%-20s (the camera delivered %d of the %.0f frames %.0f s at %.1f fps would be: it is the limit)"
                  % ("", r["written"] + r["lost"], expected, args.seconds, args.fps))
    print("\nload average at end: %s" % " ".join("%.2f" % v for v in os.getloadavg()))


if __name__ == "__main__":
    main()
