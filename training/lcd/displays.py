"""Where lcd-acquire shows its images: a real full-screen window (WindowDisplay, OpenCV highgui,
Qt5 in Debian's build) or the fake camera's simulated screen (FakeCameraScreen, the protocol of
tests/fake-camera/README.md, "The LCD scene": the writer side).

Both have `size` (the screen's width, height in pixels) and `show(image, label)`, which returns
once the image is on the screen: WindowDisplay after `settle_seconds`, FakeCameraScreen when the
camera acknowledged the image, returning the id of the first frame that shows it."""
import ctypes
import ctypes.util
import os
import re
import time
from pathlib import Path

import cv2
import numpy as np

SCREEN_MAGIC = "polard-lcd-screen 1"
SHOWN_MAGIC = "polard-lcd-shown 1"


class DisplayError(RuntimeError):
    pass


def _as_grey8(image, size):
    img = np.asarray(image)
    if img.ndim != 2:
        raise DisplayError("shown image: %d dimensions; accepted: a grey image [height, width]" % img.ndim)
    if (img.shape[1], img.shape[0]) != tuple(size):
        raise DisplayError("shown image is %dx%d; the screen is %dx%d" % (img.shape[1], img.shape[0], *size))
    if img.dtype == np.uint8:
        return img
    if img.dtype == np.uint16:
        return img  # 16-bit grey PNG is part of the protocol; a window shows it scaled
    return (np.clip(img.astype(np.float64), 0, 1) * 255 + 0.5).astype(np.uint8)


# ----------------------------------------------------------------------------------------------
# The fake camera's simulated screen (writer side).

def _read_keyed(path, magic):
    """{key: value text} of a protocol file, or None when missing/unreadable/not ours."""
    try:
        lines = Path(path).read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or lines[0].strip() != magic:
        return None
    out = {}
    for line in lines[1:]:
        parts = line.strip().split(None, 1)
        if len(parts) == 2:
            out[parts[0]] = parts[1]
    return out


def _write_atomic(path, text):
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class FakeCameraScreen:
    """The simulated screen in `directory`: show() writes <name>.png and screen.txt (tmp + rename)
    and waits for the camera's shown.txt with that version."""

    def __init__(self, directory, size, timeout_s=20.0, poll_s=0.01):
        self.dir = Path(directory)
        if not self.dir.is_dir():
            raise DisplayError("--simulate-screen %s: not a directory (the fake camera's --lcd-screen DIR)" % directory)
        self.size = (int(size[0]), int(size[1]))
        self.timeout_s = float(timeout_s)
        self.poll_s = float(poll_s)
        self.homography = None
        self.version = 0
        for name, magic in (("screen.txt", SCREEN_MAGIC), ("shown.txt", SHOWN_MAGIC)):
            d = _read_keyed(self.dir / name, magic)
            if d and re.fullmatch(r"\d+", d.get("version", "")):
                self.version = max(self.version, int(d["version"]))  # versions only grow, across sessions too
        self._current_image = None
        self.describe = "fake-camera:%s" % self.dir

    def set_pose(self, homography):
        H = np.asarray(homography, dtype=np.float64).reshape(3, 3)
        if not np.all(np.isfinite(H)):
            raise DisplayError("homography %r: accepted 9 finite numbers" % (H.ravel().tolist(),))
        self.homography = H

    def show(self, image, label="image"):
        """Shows `image` (grey, the screen's size); returns the frame id the camera acknowledged."""
        if self.homography is None:
            raise DisplayError("FakeCameraScreen.show before set_pose: no homography for the screen")
        if not re.fullmatch(r"[A-Za-z0-9._-]+", label):
            raise DisplayError("label %r: accepted [A-Za-z0-9._-]+" % label)
        img = _as_grey8(image, self.size)
        self.version += 1
        version = self.version
        name = "v%06d-%s.png" % (version, label)
        tmp = self.dir / (".tmp-" + name)
        if not cv2.imwrite(str(tmp), img):
            raise DisplayError("cannot write %s" % tmp)
        os.replace(tmp, self.dir / name)
        _write_atomic(self.dir / "screen.txt", "%s\nversion %d\nimage %s\nhomography %s\n" % (
            SCREEN_MAGIC, version, name, " ".join("%.17g" % v for v in self.homography.ravel())))
        frame_id = self.wait_shown(version)
        previous, self._current_image = self._current_image, name
        if previous and previous != name:
            try:
                (self.dir / previous).unlink()
            except OSError:
                pass
        return frame_id

    def wait_shown(self, version):
        deadline = time.monotonic() + self.timeout_s
        while True:
            d = _read_keyed(self.dir / "shown.txt", SHOWN_MAGIC)
            if d and d.get("version") == str(version):
                f = d.get("frame_id", "")
                if not re.fullmatch(r"\d+", f):
                    raise DisplayError("%s: frame_id %r; accepted: an unsigned integer" % (self.dir / "shown.txt", f))
                return int(f)
            if time.monotonic() > deadline:
                seen = d.get("version") if d else "none"
                raise DisplayError("the fake camera did not acknowledge screen version %d in %s within %.0f s "
                                   "(shown.txt has version %s): is polar-fake-camera running with "
                                   "--scene lcd --lcd-screen %s?" % (version, self.dir, self.timeout_s, seen, self.dir))
            time.sleep(self.poll_s)

    def close(self):
        pass


# ----------------------------------------------------------------------------------------------
# A real window.

class _XRRMonitorInfo(ctypes.Structure):
    _fields_ = [("name", ctypes.c_ulong), ("primary", ctypes.c_int), ("automatic", ctypes.c_int),
                ("noutput", ctypes.c_int), ("x", ctypes.c_int), ("y", ctypes.c_int),
                ("width", ctypes.c_int), ("height", ctypes.c_int), ("mwidth", ctypes.c_int),
                ("mheight", ctypes.c_int), ("outputs", ctypes.POINTER(ctypes.c_ulong))]


def x11_monitors(display=None):
    """[(name, x, y, width, height, primary)] of the X server's monitors (XRandR 1.5), in the
    server's order; DisplayError when libX11/libXrandr or the server cannot be reached."""
    libx11 = ctypes.util.find_library("X11")
    libxrr = ctypes.util.find_library("Xrandr")
    if not libx11 or not libxrr:
        raise DisplayError("cannot list monitors: libX11/libXrandr not found (Debian: libx11-6, libxrandr2); "
                           "give --window-geometry WxH+X+Y")
    x11 = ctypes.CDLL(libx11)
    xrr = ctypes.CDLL(libxrr)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XDefaultRootWindow.restype = ctypes.c_ulong
    x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x11.XGetAtomName.restype = ctypes.c_void_p
    x11.XGetAtomName.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
    x11.XFree.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    xrr.XRRGetMonitors.restype = ctypes.POINTER(_XRRMonitorInfo)
    xrr.XRRGetMonitors.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.POINTER(ctypes.c_int)]
    xrr.XRRFreeMonitors.argtypes = [ctypes.POINTER(_XRRMonitorInfo)]
    name = display if display is not None else os.environ.get("DISPLAY", "")
    dpy = x11.XOpenDisplay(name.encode())
    if not dpy:
        raise DisplayError("cannot open X display %r" % name)
    try:
        n = ctypes.c_int(0)
        mons = xrr.XRRGetMonitors(dpy, x11.XDefaultRootWindow(dpy), 1, ctypes.byref(n))
        out = []
        if mons:
            for i in range(n.value):
                m = mons[i]
                p = x11.XGetAtomName(dpy, m.name) if m.name else None
                label = ctypes.string_at(p).decode(errors="replace") if p else "monitor-%d" % i
                if p:
                    x11.XFree(p)
                out.append((label, m.x, m.y, m.width, m.height, bool(m.primary)))
            xrr.XRRFreeMonitors(mons)
        return out
    finally:
        x11.XCloseDisplay(dpy)


def parse_geometry(text):
    """'WxH+X+Y' -> (x, y, w, h)."""
    m = re.fullmatch(r"(\d+)x(\d+)\+(-?\d+)\+(-?\d+)", str(text).strip())
    if not m or int(m.group(1)) < 16 or int(m.group(2)) < 16:
        raise DisplayError("--window-geometry %r: accepted WxH+X+Y, e.g. 1920x1080+1920+0 (W, H >= 16)" % text)
    w, h, x, y = (int(g) for g in m.groups())
    return x, y, w, h


def display_available():
    """None when a window can be opened here, else why not."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        return "no display: neither $DISPLAY nor $WAYLAND_DISPLAY is set (a window needs a desktop session)"
    return None


class WindowDisplay:
    """A borderless full-screen OpenCV window on monitor `monitor` (XRandR order) or at
    `geometry` (x, y, w, h). show() draws the image and waits `settle_seconds` with the window's
    events pumped, so the screen has shown it (and the LCD settled) when it returns."""

    NAME = "polard-lcd"

    def __init__(self, monitor=0, geometry=None, settle_seconds=0.5):
        why = display_available()
        if why:
            raise DisplayError(why + "; run lcd-acquire on the machine whose monitor shows the images, "
                               "or use --simulate-screen DIR with the fake camera")
        if geometry is None:
            if not os.environ.get("DISPLAY"):
                raise DisplayError("only $WAYLAND_DISPLAY is set: the monitors cannot be listed; "
                                   "give --window-geometry WxH+X+Y")
            mons = x11_monitors()
            if not mons:
                raise DisplayError("the X server %r reports no monitors; give --window-geometry WxH+X+Y"
                                   % os.environ.get("DISPLAY"))
            if not 0 <= int(monitor) < len(mons):
                raise DisplayError("--monitor %r: accepted 0..%d (%s)" % (monitor, len(mons) - 1, "; ".join(
                    "%d: %s %dx%d+%d+%d" % (i, m[0], m[3], m[4], m[1], m[2]) for i, m in enumerate(mons))))
            label, x, y, w, h, _ = mons[int(monitor)]
            self.describe = "window:%d:%s:%dx%d+%d+%d" % (int(monitor), label, w, h, x, y)
        else:
            x, y, w, h = geometry
            self.describe = "window:%dx%d+%d+%d" % (w, h, x, y)
        if not 0 <= float(settle_seconds) <= 60:
            raise DisplayError("--settle %r: accepted 0..60 seconds" % settle_seconds)
        self.settle_seconds = float(settle_seconds)
        self.geometry = (x, y, w, h)
        self.size = (w, h)
        cv2.namedWindow(self.NAME, cv2.WINDOW_NORMAL | cv2.WINDOW_GUI_NORMAL | cv2.WINDOW_KEEPRATIO)
        cv2.moveWindow(self.NAME, x, y)
        cv2.resizeWindow(self.NAME, w, h)
        cv2.imshow(self.NAME, np.zeros((h, w), np.uint8))
        self.pump(0.2)
        cv2.setWindowProperty(self.NAME, cv2.WND_PROP_FULLSCREEN, cv2.WINDOW_FULLSCREEN)
        self.pump(0.3)

    @staticmethod
    def pump(seconds):
        """Runs the window's event loop for `seconds` (at least once)."""
        end = time.monotonic() + seconds
        while True:
            cv2.waitKey(10)
            if time.monotonic() >= end:
                return

    def visible(self):
        try:
            return cv2.getWindowProperty(self.NAME, cv2.WND_PROP_VISIBLE) >= 1
        except cv2.error:
            return False

    def show(self, image, label="image"):
        img = np.asarray(image)
        if img.ndim != 2:
            raise DisplayError("shown image: accepted a grey image [height, width]")
        if not self.visible():
            raise DisplayError("the window %s was closed" % self.describe)
        cv2.imshow(self.NAME, _as_grey8(img, (img.shape[1], img.shape[0])))
        self.pump(self.settle_seconds)
        return None

    def close(self):
        try:
            cv2.destroyWindow(self.NAME)
            cv2.waitKey(1)
        except cv2.error:
            pass
