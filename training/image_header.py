"""What an image file from outside declares about itself, read before decoding a pixel.

The Python side of daemon/core/image_header.h: PNG (IHDR) and classic TIFF (first IFD, either
byte order). Training and evaluation read recorded frames and ground truth that came from
elsewhere; a small file that declares a huge image must be refused before OpenCV allocates it.
The cap and the messages match polard's tools.
"""
import os
import stat
import struct

# daemon/core/image_header.h kDefaultMaxImagePixels: 32 Mi pixels (e.g. 8192x4096); the
# largest polarization sensors have 12.3 Mpx (IMX253MZR).
DEFAULT_MAX_PIXELS = 1 << 25
_HEADER_BYTES = 1 << 16  # a first IFD past this is refused


class ImageHeaderError(Exception):
    pass


def _read_regular_file_start(path, what):
    """The first bytes of `path`, which must be a regular file (a FIFO would block)."""
    try:
        fd = os.open(str(path), os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise ImageHeaderError("%s %s: %s" % (what, path, e.strerror))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ImageHeaderError("%s %s is not a regular file" % (what, path))
        return os.read(fd, _HEADER_BYTES)
    finally:
        os.close(fd)


def _tiff_size(data, origin):
    order = "<" if data[:2] == b"II" else ">"
    if struct.unpack(order + "H", data[2:4])[0] == 43:
        raise ImageHeaderError("%s is a BigTIFF, which is not supported" % origin)
    (ifd,) = struct.unpack(order + "I", data[4:8])
    if ifd + 2 > len(data):
        raise ImageHeaderError("%s: its first TIFF directory (at byte %d) is not within the first %d bytes"
                               % (origin, ifd, _HEADER_BYTES))
    (count,) = struct.unpack(order + "H", data[ifd:ifd + 2])
    if ifd + 2 + 12 * count > len(data):
        raise ImageHeaderError("%s: its first TIFF directory is truncated" % origin)
    found = {}
    for i in range(count):
        tag, kind, n, value = struct.unpack(order + "HHII", data[ifd + 2 + 12 * i:ifd + 14 + 12 * i])
        if tag not in (256, 257):
            continue
        if tag in found:
            raise ImageHeaderError("%s: its TIFF directory gives %s twice" % (origin, {256: "ImageWidth", 257: "ImageLength"}[tag]))
        if kind == 3:  # SHORT: the value sits in the first two bytes of the field
            value = struct.unpack(order + "H", data[ifd + 10 + 12 * i:ifd + 12 + 12 * i])[0]
        elif kind != 4:
            raise ImageHeaderError("%s: TIFF tag %d has type %d, not SHORT or LONG" % (origin, tag, kind))
        found[tag] = value
    return found.get(256, 0), found.get(257, 0)


def probe_image_header(path, what="image"):
    """(format, width, height) of a PNG or classic TIFF file, from its header only."""
    data = _read_regular_file_start(path, what)
    origin = "%s %s" % (what, path)
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        if len(data) < 24 or data[12:16] != b"IHDR":
            raise ImageHeaderError("%s: truncated PNG header" % origin)
        width, height = struct.unpack(">II", data[16:24])
        fmt = "PNG"
    elif data[:4] in (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+"):
        width, height = _tiff_size(data, origin)
        fmt = "TIFF"
    else:
        raise ImageHeaderError("%s is neither PNG nor TIFF (accepted: PNG, classic TIFF)" % origin)
    if width == 0 or height == 0:
        raise ImageHeaderError("%s declares no width or height" % origin)
    return fmt, width, height


def check_image_file(path, max_pixels=DEFAULT_MAX_PIXELS, what="image"):
    """probe_image_header, then refuses a declared size above max_pixels."""
    fmt, width, height = probe_image_header(path, what)
    if width * height > max_pixels:
        raise ImageHeaderError("%s %s declares %dx%d = %d pixels, more than the cap of %d pixels"
                               % (what, path, width, height, width * height, max_pixels))
    return fmt, width, height
