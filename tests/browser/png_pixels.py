"""The pixels of a PNG as a numpy array (H, W, channels), for the screenshots Chromium takes:
8-bit greyscale, RGB or RGBA, non-interlaced (what Page.captureScreenshot writes). zlib and
numpy only (Debian's python3-numpy; no PIL in this environment)."""
import struct
import zlib

import numpy as np

_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}


def png_pixels(data):
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG (signature %r)" % data[:8])
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("PNG without IHDR")
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in _CHANNELS or interlace:
        raise ValueError("PNG of depth %d, colour type %d, interlace %d: only 8-bit non-interlaced grey/RGB/RGBA"
                         % (depth, colour, interlace))
    bpp = _CHANNELS[colour]
    stride = width * bpp
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8)
    if raw.size != height * (stride + 1):
        raise ValueError("PNG data of %d bytes, expected %d" % (raw.size, height * (stride + 1)))
    rows = raw.reshape(height, stride + 1)
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        kind, line = rows[y, 0], rows[y, 1:].astype(np.int32)
        if kind == 0:
            cur = line
        elif kind == 1:  # Sub: a running sum per channel
            cur = np.cumsum(line.reshape(width, bpp), axis=0).reshape(stride) % 256
        elif kind == 2:  # Up
            cur = (line + prev) % 256
        elif kind in (3, 4):  # Average, Paeth: each byte needs the one decoded before it
            cur = np.zeros(stride, dtype=np.int32)
            p = prev.tolist()
            c = [0] * stride
            src = line.tolist()
            for i in range(stride):
                a = c[i - bpp] if i >= bpp else 0
                b = p[i]
                if kind == 3:
                    c[i] = (src[i] + ((a + b) >> 1)) & 255
                else:
                    up_left = p[i - bpp] if i >= bpp else 0
                    est = a + b - up_left
                    pa, pb, pc = abs(est - a), abs(est - b), abs(est - up_left)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else up_left)
                    c[i] = (src[i] + pred) & 255
            cur = np.array(c, dtype=np.int32)
        else:
            raise ValueError("PNG row %d has filter type %d" % (y, kind))
        out[y] = cur
        prev = cur
    return out.reshape(height, width, bpp)
