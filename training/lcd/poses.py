"""A simulated pose plan: K poses of a flat screen in front of a pinhole camera, as
homographies screen -> sensor in the conventions of training/lcd/session.py (screen pixel (i, j)
centred at (i + 0.5, j + 0.5), sensor coordinates in full-sensor pixels likewise).

The in-plane rotation ("roll") of pose k is drawn from the k-th of K equal strata of [0, 180)
degrees, so the plan covers 0..180; the tilt (the angle between the screen's normal and the
optical axis) is drawn in [0, max_tilt] about a random in-plane axis, with the last pose of
every few at the full tilt. The screen is placed at the distance where its image fills a drawn
fraction of the camera window and moved sideways within what is left, so that the whole screen
(and so its whole board) is inside the window, at least `margin` pixels from its edges."""
import math
from dataclasses import dataclass

import numpy as np


class PosePlanError(ValueError):
    pass


@dataclass
class SimPose:
    index: int
    roll_deg: float          # in-plane rotation of the screen, degrees in [0, 180)
    tilt_deg: float          # angle between the screen normal and the optical axis
    tilt_axis_deg: float     # direction of the tilt axis in the screen plane
    distance: float          # screen centre's depth, in units of screen pixels
    homography: np.ndarray   # [3, 3] float64, screen -> sensor

    def corners(self, screen_size):
        return project(self.homography, screen_corners(screen_size))


def screen_corners(screen_size):
    w, h = screen_size
    return np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=np.float64)


def project(H, points):
    p = np.asarray(points, dtype=np.float64)
    q = np.c_[p, np.ones(len(p))] @ np.asarray(H, dtype=np.float64).T
    return q[:, :2] / q[:, 2:3]


def rotation(axis, angle):
    """Rodrigues: rotation by `angle` radians about unit `axis`."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def pinhole_homography(screen_size, window, focal, R, t):
    """H = K [r1 r2 t] S: screen pixel coordinates (centred on the screen, 1 unit = 1 screen
    pixel) through the rigid motion (R, t) and a pinhole of focal length `focal` (sensor px)
    whose principal point is the centre of `window` = (offset_x, offset_y, width, height)."""
    ws, hs = screen_size
    ox, oy, w, h = window
    K = np.array([[focal, 0, ox + w / 2.0], [0, focal, oy + h / 2.0], [0, 0, 1.0]])
    S = np.array([[1.0, 0, -ws / 2.0], [0, 1.0, -hs / 2.0], [0, 0, 1.0]])
    H = K @ np.c_[R[:, 0], R[:, 1], t] @ S
    return H / H[2, 2]


def plan_poses(count, screen_size, window, seed, max_tilt_deg=20.0, fill=(0.7, 0.9), margin=12.0,
               focal=None):
    """`count` SimPoses for a screen of `screen_size` (w, h) seen through the camera `window`
    (offset_x, offset_y, width, height) in full-sensor pixels. Deterministic in `seed`."""
    if not 1 <= int(count) <= 1000:
        raise PosePlanError("--poses %r: accepted 1..1000" % (count,))
    ws, hs = (int(v) for v in screen_size)
    ox, oy, w, h = (float(v) for v in window)
    if ws < 16 or hs < 16:
        raise PosePlanError("screen %dx%d: accepted at least 16x16" % (ws, hs))
    if w < 64 or h < 64:
        raise PosePlanError("camera window %gx%g: the pose plan needs at least 64x64" % (w, h))
    if not 0 <= max_tilt_deg <= 60:
        raise PosePlanError("max tilt %g deg: accepted 0..60" % max_tilt_deg)
    lo, hi = fill
    if not 0.1 <= lo <= hi <= 0.95:
        raise PosePlanError("fill %r: accepted 0.1 <= low <= high <= 0.95" % (fill,))
    focal = float(focal or 1.4 * max(w, h))
    rng = np.random.default_rng([0x1CD, int(seed)])
    poses = []
    for k in range(int(count)):
        roll = 180.0 * (k + rng.uniform(0.1, 0.9)) / count
        tilt = max_tilt_deg if k % 4 == 3 else rng.uniform(0.0, max_tilt_deg)
        axis_deg = rng.uniform(0.0, 360.0)
        target = rng.uniform(lo, hi)
        shift = rng.uniform(-1.0, 1.0, size=2)
        ax = math.radians(axis_deg)
        R = rotation([0, 0, 1], math.radians(roll)) @ rotation([math.cos(ax), math.sin(ax), 0], math.radians(tilt))

        def homography(z, tx=0.0, ty=0.0):
            return pinhole_homography((ws, hs), (ox, oy, w, h), focal, R, np.array([tx, ty, z]))

        def extent(H):
            c = project(H, screen_corners((ws, hs)))
            return max(np.ptp(c[:, 0]) / w, np.ptp(c[:, 1]) / h), c

        # depth where the screen's image spans `target` of the window (extent falls with depth)
        near, far = 0.5 * focal * max(ws, hs) / max(w, h), 200.0 * focal * max(ws, hs) / min(w, h)
        for _ in range(80):
            mid = math.sqrt(near * far)
            e, _ = extent(homography(mid))
            near, far = (mid, far) if e > target else (near, mid)
        z = math.sqrt(near * far)
        # sideways: move the image's bounding box within the slack that is left
        tx = ty = 0.0
        for _ in range(4):
            _, c = extent(homography(z, tx, ty))
            cx, cy = (c[:, 0].min() + c[:, 0].max()) / 2, (c[:, 1].min() + c[:, 1].max()) / 2
            slack_x = max(0.0, (w - np.ptp(c[:, 0])) / 2 - margin)
            slack_y = max(0.0, (h - np.ptp(c[:, 1])) / 2 - margin)
            want_x = ox + w / 2 + shift[0] * 0.8 * slack_x
            want_y = oy + h / 2 + shift[1] * 0.8 * slack_y
            tx += (want_x - cx) * z / focal
            ty += (want_y - cy) * z / focal
        H = homography(z, tx, ty)
        c = project(H, screen_corners((ws, hs)))
        if (c[:, 0].min() < ox + margin or c[:, 0].max() > ox + w - margin
                or c[:, 1].min() < oy + margin or c[:, 1].max() > oy + h - margin):
            H = homography(z)  # centred: inside by construction of the fill (< 0.95)
            c = project(H, screen_corners((ws, hs)))
            if (c[:, 0].min() < ox or c[:, 0].max() > ox + w or c[:, 1].min() < oy or c[:, 1].max() > oy + h):
                raise PosePlanError("pose %d: the screen does not fit the window" % k)
        poses.append(SimPose(index=k, roll_deg=roll, tilt_deg=tilt, tilt_axis_deg=axis_deg, distance=z,
                             homography=H))
    return poses


def tilt_of(H, window, focal):
    """The tilt (degrees) of the plane a homography images, for a pinhole of `focal` whose
    principal point is the window's centre (the inverse of pinhole_homography, for tests)."""
    ox, oy, w, h = window
    K = np.array([[focal, 0, ox + w / 2.0], [0, focal, oy + h / 2.0], [0, 0, 1.0]])
    M = np.linalg.inv(K) @ np.asarray(H, dtype=np.float64)
    r1, r2 = M[:, 0], M[:, 1]
    n = np.cross(r1 / np.linalg.norm(r1), r2 / np.linalg.norm(r2))
    return math.degrees(math.acos(min(1.0, abs(n[2]) / np.linalg.norm(n))))
