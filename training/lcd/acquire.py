"""`python3 -m training lcd-acquire SESSION`: the acquisition of the PFADN paper's LCD method.

For each of K poses of the screen in front of the camera, three images are shown full-screen —
the ChArUco board, a natural image and black — and each is captured through polard (`polarctl
snapshot`, raw codes and the frame's header) with the exposure locked. The board capture is
checked live: the board must be detected (training.lcd.board.detect_board on S0 = the 2x2 box sum
of the raw codes, which does not depend on the mosaic phase) and the codes must not be saturated.
Interactively (a real window, a terminal), the tool prompts between poses and offers a retry
when the check fails; otherwise a failed check is recorded in the pose's `problems` (never
silently used). session.json is written after every pose, so an interrupted session keeps its
finished poses. Layout: training/lcd/session.py; besides it, SESSION/pose-NNN/captures.json
records the frame ids taken for each shown image (and the one the simulated screen acknowledged).
The camera's window, pixel format, mosaic phase, exposure and gain (read, and the auto features
switched off where polard offers them) are in session.camera.

Displays: a real full-screen window on --monitor N (OpenCV highgui), or --simulate-screen DIR,
the fake camera's simulated screen (polar-fake-camera --scene lcd --lcd-screen DIR): there the
tool also plans the poses itself (training/lcd/poses.py, --sim-seed), writes each pose's
homography into the session, and takes a capture again until its frame is at or after the one
the camera acknowledged for the shown image."""
import argparse
import datetime
import json
import math
import os
import re
import sys
from pathlib import Path

import cv2
import numpy as np

from . import session as sess
from .polard_control import Polard, PolarctlError, frame_at_or_after, mosaic_cell

# Natural images never come from the packages the evaluation reserves (training/evaluate):
# a directory inside one of these is refused.
RESERVED_IMAGE_DIRS = (
    ("plasma-workspace-wallpapers", "/usr/share/wallpapers"),
    ("gnome-control-center-data", "/usr/share/gnome-control-center"),
    ("gnome-control-center-data", "/usr/share/pixmaps/faces"),
    ("python3-skimage", "/usr/lib/python3/dist-packages/skimage"),
)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp")
SIM_SETTINGS = {
    # --sim-settings keys (the fake camera's LCD options, recorded in session.simulation)
    "alpha_deg": (float, -360.0, 360.0),
    "gamma": (float, 0.1, 10.0),
    "black": (float, 0.0, 1.0),
    "gain": (float, 0.0, 100.0),
    "ambient": (float, 0.0, 100.0),
    "crosstalk": (float, 0.0, 0.25),
    "polariser_offsets_deg": (list, -45.0, 45.0),
    "noise": (bool, None, None),
    "seed": (int, 0, 2 ** 31 - 1),
}
SATURATION = 0.995          # a code at/above this share of full scale counts as saturated
DARK = 0.01                 # inside the screen, S0(image) - S0(black) below this share of full scale
DEFAULT_SIM_SCREEN = (960, 600)


class AcquireError(RuntimeError):
    pass


class Stop(Exception):
    """The user asked to stop: the finished poses are kept."""


# ----------------------------------------------------------------------------------------------
# Options

def _screen_size(text):
    m = re.fullmatch(r"(\d+)x(\d+)", str(text).strip())
    if not m or not (16 <= int(m.group(1)) <= sess.MAX_SCREEN_SIDE and 16 <= int(m.group(2)) <= sess.MAX_SCREEN_SIDE):
        raise argparse.ArgumentTypeError("%r: accepted WxH with W, H in 16..%d, e.g. 1920x1080"
                                         % (text, sess.MAX_SCREEN_SIDE))
    return int(m.group(1)), int(m.group(2))


def _ranged(kind, lo, hi, what):
    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            v = None
        if v is None or not lo <= v <= hi:
            raise argparse.ArgumentTypeError("%r: accepted %s in %s..%s" % (text, what, lo, hi))
        return v
    return parse


def parse_sim_settings(text):
    """--sim-settings JSON -> a checked dict (unknown keys and bad values are named)."""
    try:
        d = json.loads(text)
    except ValueError as e:
        raise AcquireError("--sim-settings: not JSON (%s); accepted: an object such as "
                           "'{\"alpha_deg\": 30, \"gamma\": 2.2}'" % e) from None
    if not isinstance(d, dict):
        raise AcquireError("--sim-settings: %r is not a JSON object" % (d,))
    out = {}
    for key, value in d.items():
        if key not in SIM_SETTINGS:
            raise AcquireError("--sim-settings: unknown key %r; accepted: %s" % (key, ", ".join(SIM_SETTINGS)))
        kind, lo, hi = SIM_SETTINGS[key]
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is list:
            ok = (isinstance(value, list) and len(value) == 4 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and lo <= v <= hi for v in value))
        elif kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi
        else:
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
                  and lo <= value <= hi)
        if not ok:
            accepted = ("true or false" if kind is bool else "4 numbers in [%g, %g]" % (lo, hi) if kind is list
                        else "%s in [%g, %g]" % (kind.__name__, lo, hi))
            raise AcquireError("--sim-settings: %s is %r; accepted: %s" % (key, value, accepted))
        out[key] = [float(v) for v in value] if kind is list else float(value) if kind is float else value
    return out


def add_arguments(p):
    p.add_argument("session", metavar="SESSION", help="session directory to create (must not hold a session)")
    target = p.add_mutually_exclusive_group(required=True)
    target.add_argument("--endpoint", help="polard's control endpoint, e.g. tcp://127.0.0.1:5556")
    target.add_argument("--serial", help="camera serial: polarctl reads the endpoint from CONFIG_DIR/S.conf")
    p.add_argument("--config-dir", help="polard's config directory for --serial (default: polarctl's, /etc/polard)")
    p.add_argument("--polarctl", help="the polarctl binary (default $POLAR_BUILD_DIR/client/polarctl, else PATH)")
    p.add_argument("--timeout-ms", type=_ranged(int, 100, 600000, "milliseconds"), default=5000,
                   help="polarctl's wait for each answer of polard (default %(default)s)")
    p.add_argument("--server-key", help="polard's public CURVE key (polarctl --server-key)")
    p.add_argument("--client-key", help="your secret CURVE key (polarctl --client-key)")
    p.add_argument("--poses", type=_ranged(int, 1, sess.MAX_POSES, "a pose count"), default=12,
                   help="number of screen poses K (default %(default)s; the paper's method wants >= 12)")
    p.add_argument("--screen", type=_screen_size, help="shown image size WxH (default: the monitor's size; "
                   "simulated %dx%d)" % DEFAULT_SIM_SCREEN)
    p.add_argument("--monitor", type=_ranged(int, 0, 63, "a monitor index"), default=0,
                   help="monitor for the full-screen window, in the X server's (XRandR) order (default 0)")
    p.add_argument("--window-geometry", help="WxH+X+Y of the window instead of --monitor's")
    p.add_argument("--settle", type=_ranged(float, 0.0, 60.0, "seconds"), default=None,
                   help="seconds to wait after showing an image before capturing (default 0.5; simulated 0)")
    p.add_argument("--frames-per-image", type=_ranged(int, 1, sess.MAX_FRAMES_PER_IMAGE, "frames"), default=1,
                   help="captures per shown image, averaged by lcd-truth (default %(default)s)")
    p.add_argument("--images", help="directory of natural images (your photos) shown at the poses "
                   "(default: the training split's Debian photos, else procedural images)")
    p.add_argument("--seed", type=_ranged(int, 0, 2 ** 31 - 1, "a seed"), default=0,
                   help="which natural images are shown and how they are cropped (default %(default)s)")
    p.add_argument("--simulate-screen", metavar="DIR",
                   help="the fake camera's simulated screen (polar-fake-camera --scene lcd --lcd-screen DIR)")
    p.add_argument("--sim-seed", type=_ranged(int, 0, 2 ** 31 - 1, "a seed"), default=0,
                   help="simulation: the pose plan's seed (default %(default)s)")
    p.add_argument("--sim-max-tilt", type=_ranged(float, 0.0, 60.0, "degrees"), default=20.0,
                   help="simulation: largest tilt of the screen (default %(default)s deg)")
    p.add_argument("--sim-settings", default="{}",
                   help="simulation: the fake camera's LCD settings as JSON, recorded in the session "
                   "(keys: %s)" % ", ".join(SIM_SETTINGS))
    p.add_argument("--min-corners", type=_ranged(int, 4, 10000, "a corner count"), default=12,
                   help="live check: fewest board corners a pose needs (default %(default)s)")
    p.add_argument("--max-saturated", type=_ranged(float, 0.0, 1.0, "a fraction"), default=0.001,
                   help="live check: largest fraction of saturated codes (default %(default)s)")
    p.add_argument("--no-prompt", action="store_true",
                   help="never wait for Enter (default: prompt when a real window is used from a terminal)")


# ----------------------------------------------------------------------------------------------
# Images

def s0_box(codes):
    """S0 as the 2x2 box sum of raw codes (float32 [h, w], the last row/column repeated): every
    2x2 window holds one pixel of each filter, so this does not depend on the mosaic phase."""
    c = np.asarray(codes, np.float32)
    s = c[:-1, :-1] + c[1:, :-1] + c[:-1, 1:] + c[1:, 1:]
    return np.pad(s, ((0, 1), (0, 1)), mode="edge")


def saturated_fraction(codes, bits):
    return float(np.mean(np.asarray(codes) >= SATURATION * ((1 << bits) - 1)))


def _reserved(path):
    real = os.path.realpath(path)
    for package, d in RESERVED_IMAGE_DIRS:
        if real == d or real.startswith(d + os.sep):
            return package
    return None


def fit_to_screen(img, size, rng):
    """A grey float image [0, 1] scaled to cover `size` (w, h) and cropped at a random place."""
    w, h = size
    ih, iw = img.shape
    scale = max(w / iw, h / ih)
    nw, nh = max(w, int(math.ceil(iw * scale))), max(h, int(math.ceil(ih * scale)))
    r = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    x = int(rng.integers(0, nw - w + 1))
    y = int(rng.integers(0, nh - h + 1))
    return r[y:y + h, x:x + w]


def natural_images(count, size, images_dir, seed):
    """`count` uint8 images of `size` and a description of where they came from."""
    rng = np.random.default_rng([0x1A6E, seed])
    sources = []
    if images_dir:
        d = Path(images_dir)
        if not d.is_dir():
            raise AcquireError("--images %s: not a directory" % images_dir)
        package = _reserved(d)
        if package:
            raise AcquireError("--images %s: inside %s, which the evaluation reserves; use other photos"
                               % (images_dir, package))
        files = sorted(p for p in d.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
        if not files:
            raise AcquireError("--images %s: no image files (accepted: %s)" % (images_dir, ", ".join(IMAGE_SUFFIXES)))
        for p in files:
            if _reserved(p):
                raise AcquireError("--images: %s is from %s, which the evaluation reserves" % (p, _reserved(p)))
        sources = [("file", str(p)) for p in files]
        origin = "--images %s (%d files)" % (images_dir, len(files))
    else:
        from .. import sources as photo_sources
        paths = [p for p, _, _ in photo_sources.photo_paths("train") if not _reserved(p)]
        sources = [("photo", p) for p in paths]
        origin = "the training split's photos (%d)" % len(paths) if paths else "procedural dead-leaves images"
    out = []
    order = rng.permutation(len(sources)) if sources else []
    for k in range(count):
        if sources:
            kind, path = sources[order[k % len(sources)]]
            img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
            if img is None:
                raise AcquireError("%s: not a readable image" % path)
            f = img.astype(np.float32) / 255.0
        else:
            from .. import sources as photo_sources
            f, _ = photo_sources.dead_leaves(rng, (size[1], size[0]))
        f = fit_to_screen(f, size, rng)
        out.append((np.clip(f * 255 + 0.5, 0, 255)).astype(np.uint8))
    return out, origin


# ----------------------------------------------------------------------------------------------
# Acquisition

class Acquisition:
    def __init__(self, args, out=sys.stdout):
        self.args = args
        self.out = out
        self.dir = Path(args.session)
        self.simulated = args.simulate_screen is not None
        self.prompt = (not args.no_prompt) and (not self.simulated) and sys.stdin.isatty()
        self.sim_settings = parse_sim_settings(args.sim_settings) if self.simulated else None
        if not self.simulated and args.sim_settings != "{}":
            raise AcquireError("--sim-settings is for --simulate-screen only")
        self.polard = Polard(endpoint=args.endpoint, serial=args.serial, polarctl=args.polarctl,
                             config_dir=args.config_dir, timeout_ms=args.timeout_ms,
                             server_key=args.server_key, client_key=args.client_key)
        self.display = None
        self.interrupted = False

    def say(self, text):
        print(text, file=self.out, flush=True)

    def ask(self, text):
        """The user's answer (stripped, lower case); Stop on 'q' or end of input."""
        try:
            answer = input(text).strip().lower()
        except EOFError:
            raise Stop() from None
        if answer == "q":
            raise Stop()
        return answer

    def run(self):
        a = self.args
        if sess.session_path(self.dir).exists():
            raise AcquireError("%s already holds a session (session.json); choose a new SESSION directory" % self.dir)
        status = self.polard.status()
        state = status.get("state", "")
        if state != "CAMERA_STATE_STREAMING":
            raise AcquireError("polard at %s: camera state %s; accepted: CAMERA_STATE_STREAMING (is the camera "
                               "connected and polard running?)" % (self.polard.describe, state or "unknown"))
        lock = self.polard.lock_exposure()
        for note in lock["notes"]:
            self.say("exposure: " + note)
        window = self.polard.get_values("Width", "Height", "OffsetX", "OffsetY", "PixelFormat")
        cam = status.get("camera", {})
        camera = {"serial": cam.get("serial", ""), "vendor": cam.get("vendor", ""), "model": cam.get("model", ""),
                  "sensor_width": int(cam.get("sensor_width", 0)), "sensor_height": int(cam.get("sensor_height", 0)),
                  "width": int(window["Width"]), "height": int(window["Height"]),
                  "offset_x": int(window["OffsetX"]), "offset_y": int(window["OffsetY"]),
                  "pixel_format": window["PixelFormat"], "pixel_bits": None, "phase": None,
                  "exposure_us": lock["exposure_us"], "gain_db": lock["gain_db"],
                  "exposure_auto": lock["auto"], "exposure_notes": lock["notes"]}
        self.say("camera %s: %dx%d+%d+%d %s, exposure %g us, gain %g dB (locked)" % (
            camera["serial"], camera["width"], camera["height"], camera["offset_x"], camera["offset_y"],
            camera["pixel_format"], camera["exposure_us"], camera["gain_db"]))

        from .board import board_for_screen, render_board, detect_board
        self.detect_board = detect_board
        plan = None
        if self.simulated:
            from .displays import FakeCameraScreen
            from .poses import plan_poses
            size = a.screen or DEFAULT_SIM_SCREEN
            self.display = FakeCameraScreen(a.simulate_screen, size)
            plan = plan_poses(a.poses, size, (camera["offset_x"], camera["offset_y"], camera["width"],
                                              camera["height"]), a.sim_seed, max_tilt_deg=a.sim_max_tilt)
            settle = a.settle if a.settle is not None else 0.0
        else:
            from .displays import WindowDisplay, parse_geometry
            geometry = parse_geometry(a.window_geometry) if a.window_geometry else None
            settle = a.settle if a.settle is not None else 0.5
            self.display = WindowDisplay(a.monitor, geometry, settle)
            size = a.screen or self.display.size
            if tuple(size) != tuple(self.display.size):
                self.say("note: --screen %dx%d differs from the window's %dx%d: the window scales the images "
                         "(the homography absorbs it)" % (size + self.display.size))
        self.settle = settle
        self.size = tuple(size)
        self.spec = board_for_screen(self.size[0], self.size[1])
        board = render_board(self.spec)
        black = np.zeros((self.size[1], self.size[0]), np.uint8)
        images, origin = natural_images(a.poses, self.size, a.images, a.seed)
        self.say("screen %dx%d on %s; board %dx%d squares of %g px; natural images from %s" % (
            self.size + (self.display.describe, self.spec.squares_x, self.spec.squares_y, self.spec.square_px, origin)))

        shown = self.dir / "shown"
        shown.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(shown / "board.png"), board)
        cv2.imwrite(str(shown / "black.png"), black)
        self.session = sess.Session(
            screen_width=self.size[0], screen_height=self.size[1], display=self.display.describe,
            board=self.spec.to_dict(), camera=camera, frames_per_image=a.frames_per_image,
            settle_seconds=float(settle), poses=[],
            simulation=({**self.sim_settings, "pose_seed": a.sim_seed, "max_tilt_deg": a.sim_max_tilt,
                         "poses": [{"roll_deg": p.roll_deg, "tilt_deg": p.tilt_deg, "tilt_axis_deg": p.tilt_axis_deg}
                                   for p in plan]} if self.simulated else None),
            created=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
        sess.save(self.dir, self.session)

        try:
            for k in range(a.poses):
                image_name = "shown/image-%03d.png" % k
                cv2.imwrite(str(self.dir / image_name), images[k])
                pose = sess.Pose(index=k, image=image_name)
                if plan is not None:
                    self.display.set_pose(plan[k].homography)
                    pose.simulated_homography = [float(v) for v in plan[k].homography.ravel()]
                elif self.prompt:
                    self.ask("pose %d/%d: rotate the camera or the screen (a new in-plane angle; tilt up to ~20 deg), "
                             "keep the whole screen in view, then press Enter (q to stop) " % (k + 1, a.poses))
                self.acquire_pose(pose, board, images[k], black)
                self.session.poses.append(pose)
                sess.save(self.dir, self.session)
        except Stop:
            self.say("stopped: %d pose(s) kept in %s" % (len(self.session.poses), self.dir))
        except KeyboardInterrupt:
            self.say("\ninterrupted: %d pose(s) kept in %s" % (len(self.session.poses), self.dir))
            self.interrupted = True
        finally:
            self.display.close()
        accepted = sum(1 for p in self.session.poses if p.accepted)
        self.say("session %s: %d pose(s), %d accepted" % (self.dir, len(self.session.poses), accepted))
        for p in self.session.poses:
            if p.problems:
                self.say("  pose %d: %s" % (p.index, "; ".join(p.problems)))
        return self.session

    def capture(self, pose_index, kind, acknowledged):
        """frames_per_image snapshots of what is shown: [(codes, metadata)]."""
        frames = []
        seen = set()
        for n in range(self.args.frames_per_image):
            d = sess.capture_dir(self.dir, pose_index, kind, n)
            for attempt in range(200):
                meta = self.polard.snapshot(d)
                fid = int(meta.get("frame_id", 0))
                if (acknowledged is None or frame_at_or_after(fid, acknowledged)) and fid not in seen:
                    break
            else:
                raise AcquireError("pose %d %s: 200 snapshots, none of a frame at or after the acknowledged frame %s "
                                   "(last frame_id %d)" % (pose_index, kind, acknowledged, fid))
            seen.add(fid)
            codes, meta = sess.read_capture(d)
            frames.append((codes, meta))
        return frames

    def show_and_capture(self, pose_index, kind, image):
        ack = self.display.show(image, kind)
        frames = self.capture(pose_index, kind, ack)
        # which frames were taken for what the screen acknowledged (simulation), for the record
        log = self.dir / ("pose-%03d" % pose_index) / "captures.json"
        d = json.loads(log.read_text()) if log.exists() else {}
        d[kind] = {"acknowledged_frame_id": ack, "frame_ids": [int(m.get("frame_id", 0)) for _, m in frames]}
        tmp = log.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(d, indent=1) + "\n")
        os.replace(tmp, log)
        return frames

    def note_camera(self, meta):
        cam = self.session.camera
        bits = int(meta.get("pixel_bits", 0))
        if not 8 <= bits <= 16:
            raise AcquireError("snapshot metadata: pixel_bits %r; accepted 8..16" % meta.get("pixel_bits"))
        phase = mosaic_cell(meta)
        if cam["pixel_bits"] is None:
            cam["pixel_bits"], cam["phase"] = bits, phase
        elif (cam["pixel_bits"], cam["phase"]) != (bits, phase):
            raise AcquireError("the camera changed during the session: %d bits %s, now %d bits %s"
                               % (cam["pixel_bits"], cam["phase"], bits, phase))
        return bits

    def check_board(self, pose, frames):
        codes, meta = frames[0]
        bits = self.note_camera(meta)
        det = self.detect_board(s0_box(codes), self.spec)
        sat = max(saturated_fraction(c, bits) for c, _ in frames)
        problems = []
        if det is None:
            problems.append("board not detected")
        elif det.corner_count < self.args.min_corners:
            problems.append("board: %d corners, fewer than --min-corners %d" % (det.corner_count, self.args.min_corners))
        if sat > self.args.max_saturated:
            problems.append("board capture: %.2f%% of the codes saturated (at most %.2f%%): lower the exposure "
                            "or the screen's brightness" % (100 * sat, 100 * self.args.max_saturated))
        return det, sat, problems

    def acquire_pose(self, pose, board, image, black):
        a = self.args
        while True:
            frames = self.show_and_capture(pose.index, "board", board)
            det, sat_board, problems = self.check_board(pose, frames)
            line = "pose %d/%d: board %s, %.1f%% saturated" % (
                pose.index + 1, a.poses, "%d corners" % det.corner_count if det else "not detected", 100 * sat_board)
            if det is not None:
                line += ", reprojection %.2f px" % det.reprojection_rms_px
            self.say(line)
            if not problems or not self.prompt:
                break
            answer = self.ask("  %s. Fix it (move the screen into view, lower the exposure) and press Enter to "
                              "retry; 'k' keeps the pose with its problems, 'q' stops: " % "; ".join(problems))
            if answer == "k":
                break
        img_frames = self.show_and_capture(pose.index, "image", image)
        black_frames = self.show_and_capture(pose.index, "black", black)
        bits = self.session.camera["pixel_bits"]
        for kind, fr in (("image", img_frames), ("black", black_frames)):
            for _, meta in fr:
                self.note_camera(meta)
        sat_image = max(saturated_fraction(c, bits) for c, _ in img_frames)
        if sat_image > a.max_saturated:
            problems.append("image capture: %.2f%% of the codes saturated (at most %.2f%%): lower the exposure "
                            "or the screen's brightness" % (100 * sat_image, 100 * a.max_saturated))
        pose.board_detected = det is not None
        pose.board_corners = det.corner_count if det else 0
        pose.saturated_fraction = max(sat_board, sat_image)
        pose.dark_fraction = self.dark_fraction(det, pose, img_frames, black_frames, bits)
        now = self.polard.get_values("ExposureTime", "Gain")
        cam = self.session.camera
        if (abs(float(now["ExposureTime"]) - cam["exposure_us"]) > 1e-6 * max(1.0, cam["exposure_us"])
                or abs(float(now["Gain"]) - cam["gain_db"]) > 1e-6):
            problems.append("exposure changed during the pose: ExposureTime %g us, Gain %g dB (locked at %g us, %g dB)"
                            % (now["ExposureTime"], now["Gain"], cam["exposure_us"], cam["gain_db"]))
        pose.problems = problems
        if sat_image > 0:
            self.say("  image: %.2f%% saturated" % (100 * sat_image))

    def dark_fraction(self, det, pose, img_frames, black_frames, bits):
        """Inside the screen (detected, else simulated homography): the fraction of pixels whose
        S0(image) - S0(black) is below DARK of full scale."""
        if det is not None:
            H = det.homography
        elif pose.simulated_homography is not None:
            H = np.array(pose.simulated_homography).reshape(3, 3)
            cam = self.session.camera
            H = np.array([[1, 0, -cam["offset_x"]], [0, 1, -cam["offset_y"]], [0, 0, 1]], float) @ H
        else:
            return 0.0
        codes = img_frames[0][0]
        h, w = codes.shape
        corners = np.array([[0, 0], [self.size[0], 0], [self.size[0], self.size[1]], [0, self.size[1]]], float)
        q = np.c_[corners, np.ones(4)] @ H.T
        quad = (q[:, :2] / q[:, 2:3] - 0.5)
        mask = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(mask, np.round(quad * 16).astype(np.int32), 1, shift=4)
        if not mask.any():
            return 0.0
        diff = s0_box(codes) - s0_box(black_frames[0][0])
        return float(np.mean(diff[mask > 0] < DARK * 4 * ((1 << bits) - 1)))


def run(args):
    try:
        acq = Acquisition(args)
        acq.run()
        if acq.interrupted:
            sys.exit(130)
    except (AcquireError, PolarctlError, sess.SessionError) as e:
        print("lcd-acquire: %s" % e, file=sys.stderr)
        sys.exit(1)
    except Exception as e:  # the display and board modules' own errors carry their reasons
        from .displays import DisplayError
        try:
            from .board import BoardError
        except ImportError:
            BoardError = DisplayError
        if isinstance(e, (DisplayError, BoardError)):
            print("lcd-acquire: %s" % e, file=sys.stderr)
            sys.exit(1)
        raise
