"""Live view of a polard stream: the AoLP-hue / DoLP-saturation / intensity-value composite.

    polar-viewer --control tcp://127.0.0.1:5556              # window; q or Esc quits
    polar-viewer --endpoint tcp://127.0.0.1:5555 --serial S  # publish endpoint directly
    polar-viewer --control URL --frames 5 --no-window --output view.png   # headless (tests)
    polar-viewer --control URL --server-key server.key --client-key me.key_secret  # polard with CURVE

(`polar-viewer` is the installed command, `python3 -m polard.viewer` the same; in a checkout
client/python/polar_viewer.py is too.)

Hue is the angle of linear polarization (a full turn of hue per 180° of AoLP, so red is
0 and -90/+90 degrees meet), saturation the degree of linear polarization (grey where the
light is unpolarized), value the intensity scaled to its 99.5th percentile: the same
picture as composite.png of `polarctl snapshot`. The stream must carry intensity, aolp and
dolp ([publish] planes=). Needs python3-opencv besides polard.subscriber's packages.
"""
import argparse
import os
import sys

import numpy as np

from . import subscriber as polar_subscriber

NEEDED = ("intensity", "aolp", "dolp")


def composite(planes):
    """(H, W, 3) uint8 BGR image from the intensity, aolp and dolp planes."""
    import cv2
    missing = [k for k in NEEDED if k not in planes]
    if missing:
        raise polar_subscriber.PolarWireError(
            "the stream carries %s but the composite needs %s: add %s to [publish] planes= in polard's config"
            % (", ".join(sorted(planes)) or "no planes", ", ".join(NEEDED), ", ".join(missing)))
    s0, aolp, dolp = (np.nan_to_num(planes[k]) for k in NEEDED)
    top = max(float(np.percentile(s0, 99.5)), 1e-6)
    value = np.clip(s0 * (255.0 / top), 0, 255).astype(np.uint8)
    # OpenCV's 8-bit hue runs 0..180 for 0..360 degrees; AoLP's period is 180 degrees.
    hue = np.mod(np.rint((aolp + np.pi / 2) * (180.0 / np.pi)), 180).astype(np.uint8)
    saturation = np.clip(np.rint(dolp * 255.0), 0, 255).astype(np.uint8)
    return cv2.cvtColor(np.dstack([hue, saturation, value]), cv2.COLOR_HSV2BGR)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--control", metavar="URL", help="polard's control endpoint (finds publish endpoint and serial)")
    where.add_argument("--endpoint", metavar="URL", help="polard's publish endpoint (needs --serial)")
    p.add_argument("--serial", help="camera serial, with --endpoint")
    p.add_argument("--frames", type=int, default=0, help="stop after N frames (0: until q, Esc or Ctrl-C)")
    p.add_argument("--no-window", action="store_true", help="open no window (headless; use with --output)")
    p.add_argument("--output", metavar="PNG", help="write the last composite to this file")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for each frame")
    p.add_argument("--proto-python", metavar="DIR", help="folder holding polar/v1/frame_pb2.py")
    polar_subscriber.polar_curve.add_key_arguments(p)
    a = p.parse_args()
    if a.endpoint and not a.serial:
        p.error("--endpoint needs --serial")
    if a.frames < 0:
        p.error("--frames must be 0 or more")
    if a.no_window and not a.frames:
        p.error("--no-window needs --frames N (nothing would ever stop it)")
    if not a.no_window and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        p.error("no display (DISPLAY is not set): use --no-window --frames N --output FILE.png")
    try:
        import cv2
    except ImportError:
        print("polar_viewer: OpenCV for Python is missing (Debian: apt install python3-opencv)", file=sys.stderr)
        return 1

    image = None
    shown = 0
    try:
        options = dict(timeout=a.timeout, proto_python=a.proto_python, server_key=a.server_key, client_key=a.client_key)
        sub = (polar_subscriber.Subscriber.from_control(a.control, **options) if a.control else
               polar_subscriber.Subscriber(a.endpoint, a.serial, **options))
        with sub:
            for header, planes in sub:
                if sub.last_gap:
                    print(sub.last_gap, file=sys.stderr)
                image = composite(planes)
                shown += 1
                if not a.no_window:
                    cv2.imshow("polard %s" % sub.topic, image)
                    if cv2.waitKey(1) & 0xFF in (ord("q"), 27):
                        break
                if a.frames and shown >= a.frames:
                    break
            lost = sub.lost
    except (polar_subscriber.PolarWireError, TimeoutError) as e:
        print("polar_viewer: %s" % e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        lost = 0
    if a.output and image is not None:
        if not cv2.imwrite(a.output, image):
            print("polar_viewer: could not write %s" % a.output, file=sys.stderr)
            return 1
    print("polar_viewer: %d frame(s) shown, %d lost in gaps%s" % (shown, lost, ", last written to %s" % a.output
                                                                   if a.output and image is not None else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
