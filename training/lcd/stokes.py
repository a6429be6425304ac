"""Naive Stokes parameters from a normalised mosaic, at full sensor resolution, and the mosaic
phase of a snapshot.

Mosaic phase (proto/polar/v1/frame.proto MosaicPhase, training/synthetic.py filter_angles):
delivered pixel (x, y) carries the filter the sensor has at ((x + dx) & 1, (y + dy) & 1), the
sensor's own cell being  row 0: 90 45,  row 1: 135 0. polard's snapshot metadata.json holds it
as "mosaic_phase": {"dx": 1, "dy": 1, "top_left": "FILTER_ANGLE_0"} (protobuf JSON: a field at
0 is left out, so dx/dy default to 0; top_left names the filter over pixel (0, 0)).

Demosaicing is bilinear: each of the four filter planes is interpolated to every pixel with
the separable kernel [1 2 1]/2 x [1 2 1]/2 (its samples are kept where it was measured). That
puts S0, AoLP and DoLP on the sensor's own pixel grid, pixel (i, j) centred at (i + 0.5, j + 0.5)
as the homography and the truth planes are; a 2x2 superpixel estimate would be centred on the
pixel corners (a half-pixel shift) at a quarter of the resolution. BORDER_REFLECT_101 keeps a
plane's sample lattice at the image borders (pixel -1 mirrors to pixel 1, the same parity).

Units (docs/architecture.md): mosaic in [0, 1] of full scale; S0 = I0 + I90;
S1 = I0 - I90; S2 = I45 - I135; AoLP = atan2(S2, S1) / 2 in [-pi/2, pi/2).
"""
import cv2
import numpy as np

from ..synthetic import SENSOR_CELL, filter_angles

TOP_LEFT = {"FILTER_ANGLE_90": 90, "FILTER_ANGLE_45": 45, "FILTER_ANGLE_135": 135, "FILTER_ANGLE_0": 0}

_K = np.array([0.5, 1.0, 0.5], np.float32)


class PhaseError(ValueError):
    pass


def phase_from_metadata(meta, where="metadata.json"):
    """(dx, dy) from a snapshot's metadata.json ("mosaic_phase"); PhaseError names the field."""
    mp = meta.get("mosaic_phase") if isinstance(meta, dict) else None
    if not isinstance(mp, dict):
        raise PhaseError("%s: field 'mosaic_phase' is %r; accepted: an object with dx, dy (0 or 1) and/or "
                         "top_left (%s)" % (where, mp, ", ".join(TOP_LEFT)))
    dx, dy = mp.get("dx", 0), mp.get("dy", 0)
    for name, v in (("dx", dx), ("dy", dy)):
        if not (isinstance(v, int) and not isinstance(v, bool) and v in (0, 1)):
            raise PhaseError("%s: field 'mosaic_phase.%s' is %r; accepted: 0 or 1" % (where, name, v))
    top = mp.get("top_left")
    if top is not None:
        if top not in TOP_LEFT:
            raise PhaseError("%s: field 'mosaic_phase.top_left' is %r; accepted: %s"
                             % (where, top, ", ".join(TOP_LEFT)))
        if SENSOR_CELL[(dx & 1, dy & 1)] != TOP_LEFT[top]:
            if "dx" in mp or "dy" in mp:
                raise PhaseError("%s: mosaic_phase dx %d, dy %d puts the %d deg filter top left, but top_left is %s"
                                 % (where, dx, dy, SENSOR_CELL[(dx, dy)], top))
            # only top_left given: the phase it names
            (dx, dy), = [k for k, a in SENSOR_CELL.items() if a == TOP_LEFT[top]]
    return int(dx), int(dy)


def channel_planes(mosaic, phase):
    """{angle: float32 [h, w]} the four filter planes, bilinearly interpolated to every pixel."""
    m = np.asarray(mosaic, np.float32)
    if m.ndim != 2 or m.shape[0] < 2 or m.shape[1] < 2:
        raise ValueError("mosaic has shape %s; accepted: [h, w], h and w >= 2" % (m.shape,))
    angles = filter_angles(m.shape, phase)
    out = {}
    for a in (0, 45, 90, 135):
        sel = (angles == a).astype(np.float32)
        out[a] = cv2.sepFilter2D(m * sel, cv2.CV_32F, _K, _K, borderType=cv2.BORDER_REFLECT_101)
    return out


def naive_stokes(mosaic, phase):
    """(S0, S1, S2) float32 [h, w] of a normalised mosaic in `phase` (dx, dy), bilinear."""
    c = channel_planes(mosaic, phase)
    s0 = 0.5 * (c[0] + c[45] + c[90] + c[135])
    return s0, c[0] - c[90], c[45] - c[135]


def naive_s0_aolp_dolp(mosaic, phase):
    """(S0, AoLP radians in [-pi/2, pi/2), DoLP) float32 [h, w]."""
    s0, s1, s2 = naive_stokes(mosaic, phase)
    aolp = wrap(0.5 * np.arctan2(s2, s1))
    dolp = np.sqrt(s1 * s1 + s2 * s2) / np.maximum(s0, 1e-12)
    return s0, aolp.astype(np.float32), dolp.astype(np.float32)


def wrap(a):
    """Angles wrapped into [-pi/2, pi/2)."""
    return (np.asarray(a) + np.pi / 2) % np.pi - np.pi / 2
