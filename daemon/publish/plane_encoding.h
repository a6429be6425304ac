#pragma once
// Turns one demosaiced frame into the plane parts of a polar.v1 message (proto/README.md §2):
// which planes, in which dtype, with which scale/offset, and the decimated preview planes.
//
// F32 planes of the frame are not copied: an EncodedPlane points into the frame's own
// buffer and shares its ownership, so the bytes stay alive until ZeroMQ has sent them.
// Integer planes are quantised into a new buffer that the EncodedPlane owns the same way.
#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include <zmq.hpp>

#include "config/daemon_config.h"
#include "core/image.h"
#include "core/polar_planes.h"
#include "core/status.h"
#include "polar/v1/frame.pb.h"

namespace polar::publish {

// What a frame offers to the encoder. Both pointers may alias one larger object (use the
// shared_ptr aliasing constructor), e.g. the pipeline's frame that holds mosaic and planes.
struct PlaneSource {
  std::shared_ptr<const PolarPlanes> planes; // s0/s1/s2/aolp/dolp, units of core/polar_planes.h
  std::shared_ptr<const ImageF> raw;         // the delivered mosaic, normalised to [0,1]; may be null
  int pixel_bits = 16;                       // significant bits of the delivered format (1..16)
};

// One plane part ready to be sent, with its descriptor. `owner` keeps `data` alive.
struct EncodedPlane {
  v1::PlaneDescriptor descriptor;
  std::shared_ptr<const void> owner;
  const void *data = nullptr;
  std::size_t bytes = 0;
};

// physical = stored * scale + offset.
struct PlaneScale {
  double scale = 1;
  double offset = 0;
};

// Config names (known_plane_names(): intensity, aolp, dolp, s1, s2, raw, validity,
// aolp_sigma) <-> wire kinds.
Result<v1::PlaneKind> plane_kind_from_name(std::string_view name);
std::string_view plane_kind_name(v1::PlaneKind kind); // "" for kinds we do not produce
v1::PlaneDtype wire_dtype(PlaneDtype dtype);
std::size_t dtype_bytes(PlaneDtype dtype);

// The scale/offset the publisher writes for a kind in a dtype (the table of proto/README.md
// §2; RAW in U16 uses 1/(2^pixel_bits - 1), i.e. stores the sensor code).
PlaneScale plane_scale(v1::PlaneKind kind, PlaneDtype dtype, int pixel_bits);

// What a snapshot that names no planes holds, as polarctl snapshot and the web view's
// /snapshot.zip get it: RAW (u16 codes), INTENSITY, AOLP, DOLP, S1, S2, and VALIDITY /
// AOLP_SIGMA when `config`'s [publish] planes has polard compute them (DaemonConfig::wants_plane).
std::vector<v1::PlaneKind> snapshot_plane_kinds(const DaemonConfig &config);
// The float image of `kind` in `planes` (INTENSITY is s0), null for RAW, VALIDITY (u8) and
// kinds we do not produce.
const ImageF *plane_image(const PolarPlanes &planes, v1::PlaneKind kind);
ImageF *plane_image(PolarPlanes &planes, v1::PlaneKind kind);
// Encodes one plane of `source` at full resolution. F32 is zero-copy; U16/U8 round to
// nearest and clamp, AoLP wraps (period pi); VALIDITY is always its U8 bits, zero-copy. Fails, naming the plane, if it is missing or
// empty, the kind is unknown or pixel_bits is outside 1..16.
Result<EncodedPlane> encode_plane(const PlaneSource &source, v1::PlaneKind kind, PlaneDtype dtype);

// The accepted preview factors: 2, 4, 8.
bool valid_preview_factor(int factor);

// Box-filters a frame's planes by `factor` (2, 4 or 8): each output pixel is the mean over
// a factor x factor block (edge blocks over the pixels that exist, so the output is
// ceil(w/factor) x ceil(h/factor)). S0, S1 and S2 are averaged; AoLP and DoLP are then
// computed from the averaged Stokes vector, i.e. AoLP is the direction of the mean of the
// doubled-angle vectors (S1, S2) = S0*DoLP*(cos 2a, sin 2a), never a mean of angles (which
// would turn +89° and -89° into 0°). When s1/s2 are absent they are rebuilt from s0, aolp
// and dolp first.
Result<PolarPlanes> downscale_planes(const PolarPlanes &planes, int factor);
// The same into `out`, reusing its planes' storage when they are large enough (a caller
// that downscales every frame then allocates, and page-faults, only once).
Status downscale_planes_into(const PolarPlanes &planes, int factor, PolarPlanes &out);

// A message part that borrows `plane.data` and holds `plane.owner` until ZeroMQ releases
// the part (on whichever thread ZeroMQ happens to release it).
zmq::message_t zero_copy_message(const EncodedPlane &plane);

} // namespace polar::publish
