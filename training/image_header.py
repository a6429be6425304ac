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
_MAX_IFD_ENTRIES = 4096


class ImageHeaderError(Exception):
    pass


def _open_regular_file(path, what):
    """A read-only descriptor of `path`, which must be a regular file (a FIFO would block)."""
    try:
        fd = os.open(str(path), os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise ImageHeaderError("%s %s: %s" % (what, path, e.strerror))
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ImageHeaderError("%s %s is not a regular file" % (what, path))
    return fd


# The tags the probe reads: the size, and the tiles that decoders allocate by.
_SIZE_TAGS = {256: "ImageWidth", 257: "ImageLength", 322: "TileWidth", 323: "TileLength"}


def _tiff_size(fd, head, origin):
    order = "<" if head[:2] == b"II" else ">"
    if struct.unpack(order + "H", head[2:4])[0] == 43:
        raise ImageHeaderError("%s is a BigTIFF, which is not supported" % origin)
    (ifd,) = struct.unpack(order + "I", head[4:8])
    raw = os.pread(fd, 2, ifd)
    if len(raw) != 2:
        raise ImageHeaderError("%s: its first TIFF directory (at byte %d) is outside the file" % (origin, ifd))
    (count,) = struct.unpack(order + "H", raw)
    if count > _MAX_IFD_ENTRIES:
        raise ImageHeaderError("%s: its first TIFF directory has %d entries, more than %d" % (origin, count, _MAX_IFD_ENTRIES))
    data = os.pread(fd, 12 * count, ifd + 2)
    if len(data) != 12 * count:
        raise ImageHeaderError("%s: its first TIFF directory is truncated" % origin)
    found = {}
    for i in range(count):
        entry = data[12 * i:12 * i + 12]
        tag, kind, n = struct.unpack(order + "HHI", entry[:8])
        if tag not in _SIZE_TAGS:
            continue
        name = _SIZE_TAGS[tag]
        if tag in found:
            raise ImageHeaderError("%s: its TIFF directory gives %s twice" % (origin, name))
        if kind == 3:  # SHORT: the value sits in the first two bytes of the field
            value = struct.unpack(order + "H", entry[8:10])[0]
        elif kind == 4:
            value = struct.unpack(order + "I", entry[8:12])[0]
        else:
            raise ImageHeaderError("%s: TIFF tag %s has type %d, not SHORT or LONG" % (origin, name, kind))
        found[tag] = value
    width, height = found.get(256, 0), found.get(257, 0)
    # Decoders size their buffers by the tile (OpenCV: 4 bytes a pixel of it), so a tile larger
    # than the image rounded up to TIFF's tile unit of 16 only serves a huge allocation.
    if 322 in found or 323 in found:
        tile_width, tile_length = found.get(322, 0), found.get(323, 0)
        if tile_width == 0 or tile_length == 0:
            raise ImageHeaderError("%s: a tiled TIFF needs nonzero TileWidth and TileLength" % origin)
        most_width, most_length = (width + 15) // 16 * 16, (height + 15) // 16 * 16
        if tile_width > most_width or tile_length > most_length:
            raise ImageHeaderError("%s: its TIFF tiles are %dx%d for a %dx%d image (a tile may be at most %dx%d, "
                                   "the image rounded up to a multiple of 16)"
                                   % (origin, tile_width, tile_length, width, height, most_width, most_length))
    return width, height


def probe_image_header(path, what="image"):
    """(format, width, height) of a PNG or classic TIFF file, from its header only."""
    fd = _open_regular_file(path, what)
    origin = "%s %s" % (what, path)
    try:
        head = os.pread(fd, 24, 0)
        if head[:8] == b"\x89PNG\r\n\x1a\n":
            if len(head) < 24 or head[12:16] != b"IHDR":
                raise ImageHeaderError("%s: truncated PNG header" % origin)
            width, height = struct.unpack(">II", head[16:24])
            fmt = "PNG"
        elif len(head) >= 8 and head[:4] in (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+"):
            width, height = _tiff_size(fd, head, origin)
            fmt = "TIFF"
        else:
            raise ImageHeaderError("%s is neither PNG nor TIFF (accepted: PNG, classic TIFF)" % origin)
    finally:
        os.close(fd)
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
