"""The ChArUco board shown on the LCD screen: its layout (BoardSpec), rendering, and detection
in a sensor image giving the screen -> sensor homography.

Coordinates (docs/lcd-calibration.md, "Conventions", and training/lcd/session.py):
screen pixel (i, j) covers [i, i+1) x [j, j+1), its centre at (i + 0.5, j + 0.5); sensor pixels
likewise. A chessboard corner of the board lies on a pixel edge of the screen: inner corner (cx, cy)
(1 <= cx < squares_x, 1 <= cy < squares_y) is at (origin_x + cx * square_px, origin_y + cy *
square_px) in screen coordinates. OpenCV gives sensor positions integer-centred (pixel (i, j)'s
centre at (i, j)); 0.5 is added to them before the homography is fitted.

Only OpenCV 4.6's cv2.aruco API is used (CharucoBoard_create, detectMarkers,
interpolateCornersCharuco), as Debian 12 ships it.
"""
import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np

MAX_SCREEN_SIDE = 16384
MAX_SQUARES = 64


class BoardError(ValueError):
    """A board description that is not what this module accepts."""


def _dictionaries():
    return sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_") and not n.startswith("DICT_APRILTAG"))


def _dictionary_size(name):
    # DICT_5X5_100 -> 100; DICT_ARUCO_ORIGINAL -> 1024
    tail = name.rsplit("_", 1)[-1]
    return int(tail) if tail.isdigit() else 1024


@dataclass
class BoardSpec:
    squares_x: int
    squares_y: int
    square_px: float
    marker_px: float
    dictionary: str          # e.g. "DICT_5X5_100"
    screen_width: int
    screen_height: int
    origin_x: float          # board's top-left corner on the screen, screen px
    origin_y: float

    def to_dict(self):
        return asdict(self)

    @staticmethod
    def from_dict(d, where="board"):
        """A BoardSpec from a dict (e.g. session.json's "board"); BoardError names the bad field."""
        if not isinstance(d, dict):
            raise BoardError("%s: not an object (got %r)" % (where, type(d).__name__))

        def need(key, kinds, check, accepted):
            if key not in d:
                raise BoardError("%s: field %r is missing" % (where, key))
            v = d[key]
            ok = isinstance(v, kinds) and not isinstance(v, bool)
            if ok and isinstance(v, float) and not math.isfinite(v):
                ok = False
            if ok and not check(v):
                ok = False
            if not ok:
                raise BoardError("%s: field %r is %r; accepted: %s" % (where, key, v, accepted))
            return v

        unknown = sorted(set(d) - set(BoardSpec.__dataclass_fields__))
        if unknown:
            raise BoardError("%s: unknown field(s) %s; accepted: %s"
                             % (where, ", ".join(map(repr, unknown)), ", ".join(BoardSpec.__dataclass_fields__)))
        num = (int, float)
        sx = need("squares_x", int, lambda v: 3 <= v <= MAX_SQUARES, "an integer 3..%d" % MAX_SQUARES)
        sy = need("squares_y", int, lambda v: 3 <= v <= MAX_SQUARES, "an integer 3..%d" % MAX_SQUARES)
        sq = need("square_px", num, lambda v: 8 <= v <= MAX_SCREEN_SIDE, "a number of screen pixels, 8..%d"
                  % MAX_SCREEN_SIDE)
        mk = need("marker_px", num, lambda v: 0.3 * sq <= v <= 0.9 * sq,
                  "a number between 0.3 and 0.9 times square_px (%g..%g)" % (0.3 * sq, 0.9 * sq))
        names = _dictionaries()
        dic = need("dictionary", str, lambda v: v in names, "one of cv2.aruco's %s" % ", ".join(names))
        markers = (sx * sy) // 2
        if _dictionary_size(dic) < markers:
            raise BoardError("%s: field 'dictionary' is %r, which has %d markers; a %dx%d board needs %d"
                             % (where, dic, _dictionary_size(dic), sx, sy, markers))
        sw = need("screen_width", int, lambda v: 1 <= v <= MAX_SCREEN_SIDE, "an integer 1..%d" % MAX_SCREEN_SIDE)
        sh = need("screen_height", int, lambda v: 1 <= v <= MAX_SCREEN_SIDE, "an integer 1..%d" % MAX_SCREEN_SIDE)
        ox = need("origin_x", num, lambda v: v >= 0, "a number >= 0")
        oy = need("origin_y", num, lambda v: v >= 0, "a number >= 0")
        if ox + sx * sq > sw + 1e-9:
            raise BoardError("%s: origin_x + squares_x * square_px = %g exceeds screen_width %d"
                             % (where, ox + sx * sq, sw))
        if oy + sy * sq > sh + 1e-9:
            raise BoardError("%s: origin_y + squares_y * square_px = %g exceeds screen_height %d"
                             % (where, oy + sy * sq, sh))
        return BoardSpec(sx, sy, float(sq), float(mk), dic, sw, sh, float(ox), float(oy))

    def aruco_board(self):
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard_create(self.squares_x, self.squares_y, float(self.square_px),
                                             float(self.marker_px), dictionary), dictionary

    def corner_screen_points(self):
        """[(squares_x-1)*(squares_y-1), 2] screen coordinates of the inner corners, in ChArUco id
        order (row-major from the top left)."""
        cx, cy = np.meshgrid(np.arange(1, self.squares_x), np.arange(1, self.squares_y))
        return np.stack([self.origin_x + cx.ravel() * self.square_px,
                         self.origin_y + cy.ravel() * self.square_px], axis=1).astype(np.float64)


def board_for_screen(width, height, squares_long=9, margin=0.04):
    """A board filling most of a width x height screen: `squares_long` squares along the longer
    side (9: at a screen ~400 sensor pixels wide a marker cell is still ~5 sensor pixels), square
    and origin on whole screen pixels, centred, a white margin of at least `margin` of each side."""
    if not (isinstance(width, int) and isinstance(height, int) and 16 <= width <= MAX_SCREEN_SIDE
            and 16 <= height <= MAX_SCREEN_SIDE):
        raise BoardError("screen size %rx%r; accepted: integers 16..%d" % (width, height, MAX_SCREEN_SIDE))
    if not 3 <= squares_long <= MAX_SQUARES:
        raise BoardError("squares_long %r; accepted 3..%d" % (squares_long, MAX_SQUARES))
    long_side, short_side = max(width, height), min(width, height)
    n_long = squares_long
    n_short = max(3, int(round(squares_long * short_side / long_side)))
    sq = int(min(long_side * (1 - 2 * margin) / n_long, short_side * (1 - 2 * margin) / n_short))
    if sq < 8:
        raise BoardError("screen %dx%d is too small for a %dx%d board" % (width, height, n_long, n_short))
    sx, sy = (n_long, n_short) if width >= height else (n_short, n_long)
    markers = sx * sy // 2
    dictionary = "DICT_4X4_50" if markers <= 50 else "DICT_4X4_100" if markers <= 100 else "DICT_4X4_1000"
    ox = (width - sx * sq) // 2
    oy = (height - sy * sq) // 2
    return BoardSpec(sx, sy, float(sq), float(round(0.75 * sq)), dictionary, width, height, float(ox), float(oy))


def render_board(spec):
    """The board as shown: uint8 [screen_height, screen_width], white around it. Exact (drawn at
    one image pixel per screen pixel) when square_px and the origin are whole pixels; otherwise drawn
    8x finer and area-averaged (corner positions within 1/16 screen pixel)."""
    board, _ = spec.aruco_board()
    whole = all(float(v).is_integer() for v in (spec.square_px, spec.origin_x, spec.origin_y))
    f = 1 if whole else 8
    w, h = int(round(spec.squares_x * spec.square_px * f)), int(round(spec.squares_y * spec.square_px * f))
    drawn = board.draw((w, h), marginSize=0, borderBits=1)
    canvas = np.full((spec.screen_height * f, spec.screen_width * f), 255, np.uint8)
    x0, y0 = int(round(spec.origin_x * f)), int(round(spec.origin_y * f))
    canvas[y0:y0 + h, x0:x0 + w] = drawn[:canvas.shape[0] - y0, :canvas.shape[1] - x0]
    if f == 1:
        return canvas
    return cv2.resize(canvas, (spec.screen_width, spec.screen_height), interpolation=cv2.INTER_AREA)


@dataclass
class Detection:
    screen_points: np.ndarray   # [N, 2] float64, screen coordinates (centre convention)
    sensor_points: np.ndarray   # [N, 2] float64, sensor coordinates (centre convention)
    homography: np.ndarray      # [3, 3] screen -> sensor, fitted to the points
    reprojection_rms_px: float
    corner_count: int


def to_uint8(s0):
    """A float sensor image stretched to uint8 between its 0.5th and 99.5th percentiles."""
    s0 = np.asarray(s0, np.float32)
    finite = np.isfinite(s0)
    if not finite.any():
        return None
    lo, hi = np.percentile(s0[finite], [0.5, 99.5])
    if not hi > lo:
        return None
    out = (np.where(finite, s0, lo) - lo) * (255.0 / (hi - lo))
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def apply_homography(h, points):
    p = np.asarray(points, np.float64)
    q = np.concatenate([p, np.ones((len(p), 1))], axis=1) @ np.asarray(h, np.float64).T
    return q[:, :2] / q[:, 2:3]


def _charuco(img, board, dictionary, params, scale):
    """ChArUco corners in `img` (uint8), positions divided by `scale` (img may be upsampled)."""
    corners, ids, _ = cv2.aruco.detectMarkers(img, dictionary, parameters=params)
    if ids is None or len(ids) < 2:
        return None, None
    n, cc, ci = cv2.aruco.interpolateCornersCharuco(corners, ids, img, board)
    if cc is None or n is None or n < 4:
        return None, None
    pts = cc.reshape(-1, 2).astype(np.float64)
    # upsampled by `scale` with OpenCV's resize (pixel centres aligned): x = (x_s + 0.5)/scale - 0.5
    pts = (pts + 0.5) / scale - 0.5
    return pts, ci.ravel().astype(np.int64)


def _refine(s0, spec, pts, ids):
    """Each corner refined again with cv2.cornerSubPix on the float image. OpenCV 4.6's
    interpolateCornersCharuco returns corners biased by about +0.5 px in x and y (measured: an
    ideal corner on the pixel edge between 99 and 100, integer-centred 99.5, comes back at 99.99),
    while cornerSubPix itself is unbiased. The window is ~0.3 of the local square size (from a
    first homography), 2..12 px; a corner that moves more than half its window is dropped."""
    screen = spec.corner_screen_points()[ids]
    h, _ = cv2.findHomography(screen, pts + 0.5, cv2.RANSAC, 3.0)
    if h is None:
        return pts[:0], ids[:0]
    img = np.asarray(s0, np.float32)
    lo, hi = np.percentile(img[np.isfinite(img)], [0.5, 99.5])
    img = np.clip((np.nan_to_num(img, nan=lo) - lo) / max(hi - lo, 1e-12), 0, 1).astype(np.float32)
    sq = spec.square_px
    a = apply_homography(h, screen)
    size = np.minimum(np.linalg.norm(apply_homography(h, screen + [sq, 0]) - a, axis=1),
                      np.linalg.norm(apply_homography(h, screen + [0, sq]) - a, axis=1))
    half = np.clip((0.3 * size).astype(int), 2, 12)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.001)
    hh, ww = img.shape
    out, keep = [], []
    for k, (p, w) in enumerate(zip(pts, half)):
        if not (w + 1 <= p[0] < ww - w - 1 and w + 1 <= p[1] < hh - w - 1):
            continue
        r = cv2.cornerSubPix(img, p.reshape(1, 1, 2).astype(np.float32), (int(w), int(w)), (-1, -1), crit)
        r = r.reshape(2).astype(np.float64)
        if np.all(np.isfinite(r)) and np.linalg.norm(r - p) <= 0.5 * w:
            out.append(r)
            keep.append(k)
    if not out:
        return pts[:0], ids[:0]
    return np.array(out), ids[np.array(keep)]


def detect_board(s0, spec, min_corners=8, ransac_px=2.0):
    """The board in a sensor image `s0` (float [h, w], any units; sensor pixel centres at i + 0.5),
    or None when fewer than `min_corners` corners are found. Small images (or ones where few
    corners are found) are also tried upsampled 2x and lightly smoothed (noisy captures); the try
    with the most corners wins. The homography is cv2.findHomography with RANSAC (`ransac_px`)
    over the ChArUco corners; points and RMS are over its inliers."""
    s0 = np.asarray(s0)
    if s0.ndim != 2:
        raise BoardError("detect_board: s0 has shape %s; accepted: [h, w]" % (s0.shape,))
    img = to_uint8(s0)
    if img is None:
        return None
    board, dictionary = spec.aruco_board()
    params = cv2.aruco.DetectorParameters_create()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE  # ChArUco refines the chess corners
    total = (spec.squares_x - 1) * (spec.squares_y - 1)
    best = (None, None)
    tries = [(img, 1)]
    blurred = cv2.GaussianBlur(img, (0, 0), 1.0)
    up = cv2.resize(img, None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC)
    tries += [(blurred, 1), (up, 2), (cv2.GaussianBlur(up, (0, 0), 1.5), 2)]
    for im, scale in tries:
        pts, ids = _charuco(im, board, dictionary, params, scale)
        if pts is not None and (best[0] is None or len(pts) > len(best[0])):
            best = (pts, ids)
        if best[0] is not None and len(best[0]) >= total:
            break
    pts, ids = best
    if pts is None or len(pts) < min_corners:
        return None
    pts, ids = _refine(s0, spec, pts, ids)
    if len(pts) < min_corners:
        return None
    screen = spec.corner_screen_points()[ids]
    sensor = pts + 0.5
    h, inl = cv2.findHomography(screen, sensor, cv2.RANSAC, ransac_px)
    if h is None:
        return None
    inl = inl.ravel().astype(bool)
    if inl.sum() < min_corners:
        return None
    screen, sensor = screen[inl], sensor[inl]
    h2, _ = cv2.findHomography(screen, sensor, 0)   # least squares over the inliers
    if h2 is not None:
        h = h2
    h = h / h[2, 2]
    rms = float(np.sqrt(np.mean(np.sum((apply_homography(h, screen) - sensor) ** 2, axis=1))))
    return Detection(screen_points=screen, sensor_points=sensor, homography=h,
                     reprojection_rms_px=rms, corner_count=int(len(screen)))


def refine_homography(s0, board_image, spec, h, max_shift_px=2.0, iterations=30):
    """The homography `h` (screen -> sensor) refined by direct image alignment of the shown board
    to the sensor image: cv2.findTransformECC (homography motion; invariant to the capture's gain
    and offset) between `s0` (float [h, w], the board capture's S0, sensor grid) and `board_image`
    (the board as shown, screen grid), over the board and a band of its white margin. Every edge pixel of the board contributes, not only the corners, so the result
    is far less sensitive to noise and to the pixel grid's aliasing (which moves single corners by
    up to ~0.5 px when the board is imaged square to the pixel grid). Returns (h, moved_px): the
    largest change of the board's corners; the corner homography is returned unchanged (moved_px
    None) when ECC fails or would move a corner by more than max_shift_px."""
    h = np.asarray(h, np.float64)
    # ECC's mask is on the input (screen) image: the board and part of its white margin
    pad = 0.3 * spec.square_px
    mask = np.zeros((spec.screen_height, spec.screen_width), np.uint8)
    x0, y0 = int(max(0, spec.origin_x - pad)), int(max(0, spec.origin_y - pad))
    x1 = int(min(spec.screen_width, spec.origin_x + spec.squares_x * spec.square_px + pad))
    y1 = int(min(spec.screen_height, spec.origin_y + spec.squares_y * spec.square_px + pad))
    mask[y0:y1, x0:x1] = 1
    h2 = ecc_homography(s0, board_image, mask, h, iterations)
    if h2 is None:
        return h, None
    corners = spec.corner_screen_points()
    moved = float(np.max(np.linalg.norm(apply_homography(h2, corners) - apply_homography(h, corners), axis=1)))
    if not np.all(np.isfinite(h2)) or moved > max_shift_px:
        return h, None
    return h2, moved


def ecc_homography(sensor_image, screen_image, screen_mask, h, iterations=30):
    """cv2.findTransformECC (homography motion) aligning `screen_image` (screen grid, valid where
    `screen_mask` is non-zero) to `sensor_image` (sensor grid), starting from screen -> sensor `h`
    (centre conventions); the refined h, or None when ECC fails."""
    t = lambda a: np.array([[1, 0, a], [0, 1, a], [0, 0, 1.0]])
    # OpenCV indexes pixel centres at integers: screen index -> sensor index is T(-.5) h T(.5)
    m = t(-0.5) @ np.asarray(h, np.float64) @ t(0.5)
    warp = np.linalg.inv(m)                # template (sensor) index -> input (screen) index
    warp = (warp / warp[2, 2]).astype(np.float32)
    template = np.asarray(sensor_image, np.float32)
    template = np.where(np.isfinite(template), template, 0).astype(np.float32)
    try:
        _, w = cv2.findTransformECC(template, np.asarray(screen_image, np.float32), warp, cv2.MOTION_HOMOGRAPHY,
                                    (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, iterations, 1e-6),
                                    np.asarray(screen_mask, np.uint8), 1)
    except cv2.error:
        return None
    h2 = t(0.5) @ np.linalg.inv(w.astype(np.float64)) @ t(-0.5)
    h2 = h2 / h2[2, 2]
    return h2 if np.all(np.isfinite(h2)) else None
