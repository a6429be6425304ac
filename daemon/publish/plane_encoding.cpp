#include "publish/plane_encoding.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "demosaic/confidence_planes.h"

namespace polar::publish {
namespace {

static_assert(std::endian::native == std::endian::little,
              "plane parts are little-endian and sent as they lie in memory");

struct KindName {
  v1::PlaneKind kind;
  std::string_view name;
};
// In the order of known_plane_names().
constexpr KindName kKindNames[] = {
    {v1::PLANE_KIND_INTENSITY, "intensity"}, {v1::PLANE_KIND_AOLP, "aolp"}, {v1::PLANE_KIND_DOLP, "dolp"},
    {v1::PLANE_KIND_S1, "s1"},               {v1::PLANE_KIND_S2, "s2"},     {v1::PLANE_KIND_RAW, "raw"},
    {v1::PLANE_KIND_VALIDITY, "validity"},   {v1::PLANE_KIND_AOLP_SIGMA, "aolp_sigma"},
};

std::string accepted_names() {
  std::string s;
  for (const auto &k : kKindNames)
    s += (s.empty() ? "" : ", ") + std::string(k.name);
  return s;
}

// NaN has no meaningful code; it is written as the code of physical 0 rather than as
// whatever the float-to-int conversion happens to produce.
inline double finite_or_zero(float v) { return v == v ? double(v) : 0.0; }

// round-to-nearest with clamping to [0, max code].
template <typename T> void quantise_clamped(const ImageF &in, PlaneScale s, T *out) {
  constexpr double max_code = double(std::numeric_limits<T>::max());
  const double inv = 1.0 / s.scale;
  const float *src = in.data();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = std::clamp((finite_or_zero(src[i]) - s.offset) * inv, 0.0, max_code);
    out[i] = T(x + 0.5); // x >= 0, so truncation is floor
  }
}

// round-to-nearest modulo 2^bits: the code range covers one period (pi) of the angle.
template <typename T> void quantise_periodic(const ImageF &in, PlaneScale s, T *out) {
  constexpr std::int64_t mask = std::int64_t(std::numeric_limits<T>::max());
  constexpr double limit = double(1 << 30); // keeps infinities and absurd values inside int64
  const double inv = 1.0 / s.scale;
  const float *src = in.data();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::clamp((finite_or_zero(src[i]) - s.offset) * inv, -limit, limit) + 0.5;
    std::int64_t q = std::int64_t(r);
    q -= double(q) > r ? 1 : 0; // floor for negative r
    out[i] = T(q & mask);
  }
}

template <typename T>
EncodedPlane quantised_plane(const ImageF &image, v1::PlaneKind kind, PlaneScale s, v1::PlaneDescriptor desc) {
  auto buffer = std::make_shared<Image<T>>(image.width(), image.height());
  if (kind == v1::PLANE_KIND_AOLP)
    quantise_periodic(image, s, buffer->data());
  else
    quantise_clamped(image, s, buffer->data());
  EncodedPlane plane;
  plane.descriptor = std::move(desc);
  plane.data = buffer->data();
  plane.bytes = buffer->bytes();
  plane.owner = std::move(buffer);
  return plane;
}

bool same_size(const ImageF &a, const ImageF &b) { return a.width() == b.width() && a.height() == b.height(); }

void release_owner(void * /*data*/, void *hint) { delete static_cast<std::shared_ptr<const void> *>(hint); }

// The validity bits as they are (U8, scale 1, no copy), whatever the stream's dtype.
Result<EncodedPlane> validity_plane(const PlaneSource &source) {
  if (!source.planes || source.planes->validity.empty())
    return Status::error("plane 'validity' requested but the frame's validity image is empty (it is computed only "
                         "when [publish] planes lists validity)");
  const ImageU8 &image = source.planes->validity;
  EncodedPlane plane;
  plane.descriptor.set_kind(v1::PLANE_KIND_VALIDITY);
  plane.descriptor.set_dtype(v1::PLANE_DTYPE_U8);
  plane.descriptor.set_width(std::uint32_t(image.width()));
  plane.descriptor.set_height(std::uint32_t(image.height()));
  plane.descriptor.set_scale(1.0);
  plane.descriptor.set_offset(0.0);
  plane.descriptor.set_byte_size(std::uint64_t(image.size()));
  plane.data = image.data();
  plane.bytes = image.bytes();
  plane.owner = std::shared_ptr<const void>(source.planes, image.data());
  return plane;
}

} // namespace

std::vector<v1::PlaneKind> snapshot_plane_kinds(const DaemonConfig &config) {
  std::vector<v1::PlaneKind> kinds = {v1::PLANE_KIND_RAW, v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP,
                                      v1::PLANE_KIND_DOLP, v1::PLANE_KIND_S1, v1::PLANE_KIND_S2};
  // Only what the pipeline computes: asking for more would refuse the snapshot.
  if (config.wants_plane("validity"))
    kinds.push_back(v1::PLANE_KIND_VALIDITY);
  if (config.wants_plane("aolp_sigma"))
    kinds.push_back(v1::PLANE_KIND_AOLP_SIGMA);
  return kinds;
}

ImageF *plane_image(PolarPlanes &p, v1::PlaneKind kind) {
  switch (kind) {
  case v1::PLANE_KIND_INTENSITY: return &p.s0;
  case v1::PLANE_KIND_AOLP: return &p.aolp;
  case v1::PLANE_KIND_DOLP: return &p.dolp;
  case v1::PLANE_KIND_S1: return &p.s1;
  case v1::PLANE_KIND_S2: return &p.s2;
  case v1::PLANE_KIND_AOLP_SIGMA: return &p.aolp_sigma;
  default: return nullptr;
  }
}

const ImageF *plane_image(const PolarPlanes &p, v1::PlaneKind kind) {
  return plane_image(const_cast<PolarPlanes &>(p), kind); // the same members, read only
}

Result<v1::PlaneKind> plane_kind_from_name(std::string_view name) {
  for (const auto &k : kKindNames)
    if (k.name == name)
      return k.kind;
  return Status::error("unknown plane '" + std::string(name) + "'; accepted: " + accepted_names());
}

std::string_view plane_kind_name(v1::PlaneKind kind) {
  for (const auto &k : kKindNames)
    if (k.kind == kind)
      return k.name;
  return {};
}

v1::PlaneDtype wire_dtype(PlaneDtype dtype) {
  switch (dtype) {
  case PlaneDtype::F32: return v1::PLANE_DTYPE_F32;
  case PlaneDtype::U16: return v1::PLANE_DTYPE_U16;
  case PlaneDtype::U8: return v1::PLANE_DTYPE_U8;
  }
  return v1::PLANE_DTYPE_UNSPECIFIED;
}

std::size_t dtype_bytes(PlaneDtype dtype) {
  switch (dtype) {
  case PlaneDtype::F32: return 4;
  case PlaneDtype::U16: return 2;
  case PlaneDtype::U8: return 1;
  }
  return 0;
}

PlaneScale plane_scale(v1::PlaneKind kind, PlaneDtype dtype, int pixel_bits) {
  if (dtype == PlaneDtype::F32 || kind == v1::PLANE_KIND_VALIDITY)
    return {1.0, 0.0};
  const bool u16 = dtype == PlaneDtype::U16;
  const double max_code = u16 ? 65535.0 : 255.0;
  switch (kind) {
  case v1::PLANE_KIND_INTENSITY: return {2.0 / max_code, 0.0};
  case v1::PLANE_KIND_AOLP: return {std::numbers::pi / (max_code + 1.0), -std::numbers::pi / 2};
  case v1::PLANE_KIND_DOLP: return {1.0 / max_code, 0.0};
  case v1::PLANE_KIND_S1:
  case v1::PLANE_KIND_S2: return {2.0 / max_code, -1.0};
  case v1::PLANE_KIND_AOLP_SIGMA: return {kAolpSigmaCap / max_code, 0.0}; // its range tops at the cap
  case v1::PLANE_KIND_RAW:
    if (u16)
      return {1.0 / double((1u << std::clamp(pixel_bits, 1, 16)) - 1u), 0.0};
    return {1.0 / 255.0, 0.0};
  default: return {1.0, 0.0};
  }
}

Result<EncodedPlane> encode_plane(const PlaneSource &source, v1::PlaneKind kind, PlaneDtype dtype) {
  const std::string name(plane_kind_name(kind));
  if (name.empty())
    return Status::error("cannot encode plane kind " + std::to_string(int(kind)) + "; accepted: " + accepted_names());
  if (source.pixel_bits < 1 || source.pixel_bits > 16)
    return Status::error("pixel_bits " + std::to_string(source.pixel_bits) + " is outside 1..16");

  if (kind == v1::PLANE_KIND_VALIDITY)
    return validity_plane(source);

  const ImageF *image = nullptr;
  std::shared_ptr<const void> frame_owner;
  if (kind == v1::PLANE_KIND_RAW) {
    image = source.raw.get();
    frame_owner = source.raw;
  } else if (source.planes) {
    image = plane_image(*source.planes, kind);
    frame_owner = source.planes;
  }
  if (!image)
    return Status::error("plane '" + name + "' requested but the frame has no " +
                         (kind == v1::PLANE_KIND_RAW ? "raw mosaic" : "demosaiced planes"));
  if (image->empty())
    return Status::error("plane '" + name + "' requested but the frame's " + name + " image is empty" +
                         (kind == v1::PLANE_KIND_AOLP_SIGMA ? " (it is computed only when [publish] planes lists "
                                                              "aolp_sigma)"
                                                            : ""));

  const PlaneScale s = plane_scale(kind, dtype, source.pixel_bits);
  v1::PlaneDescriptor desc;
  desc.set_kind(kind);
  desc.set_dtype(wire_dtype(dtype));
  desc.set_width(std::uint32_t(image->width()));
  desc.set_height(std::uint32_t(image->height()));
  desc.set_scale(s.scale);
  desc.set_offset(s.offset);
  desc.set_byte_size(std::uint64_t(image->size()) * dtype_bytes(dtype));

  switch (dtype) {
  case PlaneDtype::F32: {
    EncodedPlane plane;
    plane.descriptor = std::move(desc);
    plane.data = image->data();
    plane.bytes = image->bytes();
    // Aliasing constructor: shares ownership of the whole frame, points at this plane.
    plane.owner = std::shared_ptr<const void>(std::move(frame_owner), image->data());
    return plane;
  }
  case PlaneDtype::U16: return quantised_plane<std::uint16_t>(*image, kind, s, std::move(desc));
  case PlaneDtype::U8: return quantised_plane<std::uint8_t>(*image, kind, s, std::move(desc));
  }
  return Status::error("plane '" + name + "': unknown dtype");
}

bool valid_preview_factor(int factor) { return factor == 2 || factor == 4 || factor == 8; }

Result<PolarPlanes> downscale_planes(const PolarPlanes &in, int factor) {
  PolarPlanes out;
  if (auto s = downscale_planes_into(in, factor, out); !s.ok())
    return s;
  return out;
}

Status downscale_planes_into(const PolarPlanes &in, int factor, PolarPlanes &out) {
  if (!valid_preview_factor(factor))
    return Status::error("preview downscale factor " + std::to_string(factor) + " is not accepted; accepted: 2, 4, 8");
  if (in.s0.empty())
    return Status::error("cannot downscale: the frame's intensity (s0) plane is empty");
  const bool have_stokes = same_size(in.s1, in.s0) && same_size(in.s2, in.s0);
  if (!have_stokes && !(same_size(in.aolp, in.s0) && same_size(in.dolp, in.s0)))
    return Status::error("cannot downscale: the frame has neither s1/s2 nor aolp/dolp planes of the intensity's size");

  const int w_in = in.s0.width(), h_in = in.s0.height();
  const int w = (w_in + factor - 1) / factor, h = (h_in + factor - 1) / factor;
  out.resize(w, h);

  const std::size_t n_out = std::size_t(w);
  std::vector<double> acc0(n_out), acc1(n_out), acc2(n_out);
  for (int oy = 0; oy < h; ++oy) {
    std::fill(acc0.begin(), acc0.end(), 0.0);
    std::fill(acc1.begin(), acc1.end(), 0.0);
    std::fill(acc2.begin(), acc2.end(), 0.0);
    const int y0 = oy * factor, y1 = std::min(h_in, y0 + factor);
    for (int y = y0; y < y1; ++y) {
      const float *s0 = in.s0.row(y);
      for (int ox = 0; ox < w; ++ox) {
        const int x0 = ox * factor, x1 = std::min(w_in, x0 + factor);
        double a0 = 0, a1 = 0, a2 = 0;
        if (have_stokes) {
          const float *s1 = in.s1.row(y), *s2 = in.s2.row(y);
          for (int x = x0; x < x1; ++x) {
            a0 += s0[x];
            a1 += s1[x];
            a2 += s2[x];
          }
        } else {
          const float *aolp = in.aolp.row(y), *dolp = in.dolp.row(y);
          for (int x = x0; x < x1; ++x) {
            const double polarized = double(s0[x]) * dolp[x];
            a0 += s0[x];
            a1 += polarized * std::cos(2.0 * aolp[x]);
            a2 += polarized * std::sin(2.0 * aolp[x]);
          }
        }
        acc0[std::size_t(ox)] += a0;
        acc1[std::size_t(ox)] += a1;
        acc2[std::size_t(ox)] += a2;
      }
    }
    for (int ox = 0; ox < w; ++ox) {
      const int x0 = ox * factor, x1 = std::min(w_in, x0 + factor);
      const double n = double(x1 - x0) * double(y1 - y0);
      const double m0 = acc0[std::size_t(ox)] / n, m1 = acc1[std::size_t(ox)] / n, m2 = acc2[std::size_t(ox)] / n;
      out.s0.at(ox, oy) = float(m0);
      out.s1.at(ox, oy) = float(m1);
      out.s2.at(ox, oy) = float(m2);
      float aolp = float(0.5 * std::atan2(m2, m1));
      if (aolp >= float(std::numbers::pi / 2)) // atan2's +pi is the same orientation as -pi/2
        aolp -= float(std::numbers::pi);
      out.aolp.at(ox, oy) = aolp;
      out.dolp.at(ox, oy) = m0 > 0 ? float(std::min(1.0, std::hypot(m1, m2) / m0)) : 0.0f;
    }
  }
  return {};
}

zmq::message_t zero_copy_message(const EncodedPlane &plane) {
  if (plane.bytes == 0 || !plane.data)
    return zmq::message_t();
  // The hint owns one reference; ZeroMQ calls release_owner exactly once when the last
  // copy of the part (one per subscriber) is gone.
  auto hint = std::make_unique<std::shared_ptr<const void>>(plane.owner);
  zmq::message_t message(const_cast<void *>(plane.data), plane.bytes, &release_owner, hint.get());
  hint.release();
  return message;
}

} // namespace polar::publish
