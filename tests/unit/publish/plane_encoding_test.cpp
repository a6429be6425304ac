// Plane encoding for published messages: the scale/offset table of proto/README.md §2,
// quantisation (rounding, clamping, AoLP wrapping), zero-copy F32 planes, and the
// preview box filter that averages AoLP as doubled-angle vectors.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "config/daemon_config.h"
#include "publish/plane_encoding.h"
#include "random_frames.h"

namespace {

using namespace polar;
using namespace polar::publish;

constexpr double kPi = std::numbers::pi;

// Physical values of an encoded plane (memcpy: parts have no alignment guarantee).
std::vector<double> decode(const EncodedPlane &p) {
  const auto &d = p.descriptor;
  const std::size_t n = std::size_t(d.width()) * d.height();
  std::vector<double> out(n);
  const auto *bytes = static_cast<const unsigned char *>(p.data);
  for (std::size_t i = 0; i < n; ++i) {
    double stored = 0;
    if (d.dtype() == v1::PLANE_DTYPE_F32) {
      float f;
      std::memcpy(&f, bytes + 4 * i, 4);
      stored = f;
    } else if (d.dtype() == v1::PLANE_DTYPE_U16) {
      std::uint16_t u;
      std::memcpy(&u, bytes + 2 * i, 2);
      stored = u;
    } else {
      stored = bytes[i];
    }
    out[i] = stored * d.scale() + d.offset();
  }
  return out;
}

// Distance between two orientations (period pi).
double angle_distance(double a, double b) {
  double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}

// Consistent, physical random planes: S1/S2 derived from S0, AoLP, DoLP, with every
// filter intensity (S0 +- |S1,S2|)/2 inside [0,1].
std::shared_ptr<PolarPlanes> random_planes(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  auto p = std::make_shared<PolarPlanes>();
  test::fill_physical_planes(*p, w, h, rng);
  // The confidence planes: sigma over its range [0, pi/sqrt(12)], validity any of the bits.
  std::uniform_real_distribution<float> sigma(0.0f, float(kPi / std::sqrt(12.0)));
  std::uniform_int_distribution<int> bits(0, 7);
  p->aolp_sigma.resize(w, h);
  p->validity.resize(w, h);
  for (float &v : p->aolp_sigma.span())
    v = sigma(rng);
  for (std::uint8_t &v : p->validity.span())
    v = std::uint8_t(bits(rng));
  return p;
}

std::shared_ptr<ImageF> random_raw(int w, int h, int bits, unsigned seed) {
  std::mt19937 rng(seed);
  auto raw = std::make_shared<ImageF>(w, h);
  test::fill_random_codes(*raw, bits, rng);
  return raw;
}

const ImageF &source_image(const PlaneSource &s, v1::PlaneKind kind) {
  switch (kind) {
  case v1::PLANE_KIND_INTENSITY: return s.planes->s0;
  case v1::PLANE_KIND_AOLP: return s.planes->aolp;
  case v1::PLANE_KIND_DOLP: return s.planes->dolp;
  case v1::PLANE_KIND_S1: return s.planes->s1;
  case v1::PLANE_KIND_S2: return s.planes->s2;
  case v1::PLANE_KIND_AOLP_SIGMA: return s.planes->aolp_sigma;
  default: return *s.raw;
  }
}

// The kinds held as float images (every kind but VALIDITY, whose bits have tests of their own).
const v1::PlaneKind kAllKinds[] = {v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP, v1::PLANE_KIND_DOLP,
                                   v1::PLANE_KIND_S1,        v1::PLANE_KIND_S2,   v1::PLANE_KIND_RAW,
                                   v1::PLANE_KIND_AOLP_SIGMA};

TEST(PlaneEncoding, ConfigNamesMapToWireKindsAndBack) {
  const v1::PlaneKind named[] = {v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP,     v1::PLANE_KIND_DOLP,
                                 v1::PLANE_KIND_S1,        v1::PLANE_KIND_S2,       v1::PLANE_KIND_RAW,
                                 v1::PLANE_KIND_VALIDITY,  v1::PLANE_KIND_AOLP_SIGMA};
  ASSERT_EQ(known_plane_names().size(), std::size(named));
  for (std::size_t i = 0; i < known_plane_names().size(); ++i) {
    auto kind = plane_kind_from_name(known_plane_names()[i]);
    ASSERT_TRUE(kind.ok()) << kind.message();
    EXPECT_EQ(*kind, named[i]);
    EXPECT_EQ(plane_kind_name(*kind), known_plane_names()[i]);
  }
  auto bad = plane_kind_from_name("Intensity");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("'Intensity'"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("intensity, aolp, dolp, s1, s2, raw, validity, aolp_sigma"), std::string::npos)
      << bad.message();
  EXPECT_EQ(plane_kind_name(v1::PLANE_KIND_UNSPECIFIED), "");
}

TEST(PlaneEncoding, ScaleTableIsTheReadmes) {
  struct Row {
    v1::PlaneKind kind;
    double u16_scale, u16_offset, u8_scale, u8_offset;
  };
  const Row rows[] = {
      {v1::PLANE_KIND_INTENSITY, 2 / 65535.0, 0, 2 / 255.0, 0},
      {v1::PLANE_KIND_AOLP, kPi / 65536, -kPi / 2, kPi / 256, -kPi / 2},
      {v1::PLANE_KIND_DOLP, 1 / 65535.0, 0, 1 / 255.0, 0},
      {v1::PLANE_KIND_S1, 2 / 65535.0, -1, 2 / 255.0, -1},
      {v1::PLANE_KIND_S2, 2 / 65535.0, -1, 2 / 255.0, -1},
      {v1::PLANE_KIND_RAW, 1 / 4095.0, 0, 1 / 255.0, 0},
      {v1::PLANE_KIND_VALIDITY, 1, 0, 1, 0},
      {v1::PLANE_KIND_AOLP_SIGMA, kPi / std::sqrt(12.0) / 65535, 0, kPi / std::sqrt(12.0) / 255, 0},
  };
  for (const auto &r : rows) {
    SCOPED_TRACE(plane_kind_name(r.kind));
    const auto f = plane_scale(r.kind, PlaneDtype::F32, 12);
    EXPECT_EQ(f.scale, 1.0);
    EXPECT_EQ(f.offset, 0.0);
    const auto u16 = plane_scale(r.kind, PlaneDtype::U16, 12);
    EXPECT_DOUBLE_EQ(u16.scale, r.u16_scale);
    EXPECT_DOUBLE_EQ(u16.offset, r.u16_offset);
    const auto u8 = plane_scale(r.kind, PlaneDtype::U8, 12);
    EXPECT_DOUBLE_EQ(u8.scale, r.u8_scale);
    EXPECT_DOUBLE_EQ(u8.offset, r.u8_offset);
  }
  EXPECT_DOUBLE_EQ(plane_scale(v1::PLANE_KIND_RAW, PlaneDtype::U16, 8).scale, 1 / 255.0);
  EXPECT_DOUBLE_EQ(plane_scale(v1::PLANE_KIND_RAW, PlaneDtype::U16, 16).scale, 1 / 65535.0);
}

TEST(PlaneEncoding, F32PlanesPointIntoTheFrameAndShareIt) {
  PlaneSource src{random_planes(13, 7, 1), random_raw(13, 7, 12, 2), 12};
  for (auto kind : kAllKinds) {
    SCOPED_TRACE(plane_kind_name(kind));
    const long planes_before = src.planes.use_count(), raw_before = src.raw.use_count();
    auto plane = encode_plane(src, kind, PlaneDtype::F32);
    ASSERT_TRUE(plane.ok()) << plane.message();
    const ImageF &image = source_image(src, kind);
    EXPECT_EQ(plane->data, image.data()) << "F32 planes must not be copied";
    EXPECT_EQ(plane->bytes, image.bytes());
    EXPECT_EQ(plane->owner.get(), image.data());
    if (kind == v1::PLANE_KIND_RAW)
      EXPECT_EQ(src.raw.use_count(), raw_before + 1);
    else
      EXPECT_EQ(src.planes.use_count(), planes_before + 1);
    const auto &d = plane->descriptor;
    EXPECT_EQ(d.kind(), kind);
    EXPECT_EQ(d.dtype(), v1::PLANE_DTYPE_F32);
    EXPECT_EQ(d.width(), 13u);
    EXPECT_EQ(d.height(), 7u);
    EXPECT_EQ(d.scale(), 1.0);
    EXPECT_EQ(d.offset(), 0.0);
    EXPECT_EQ(d.byte_size(), 13u * 7u * 4u);
  }
}

TEST(PlaneEncoding, ValidityIsItsOwnBitsInU8WhateverTheDtype) {
  PlaneSource src{random_planes(9, 5, 4), nullptr, 12};
  for (PlaneDtype dtype : {PlaneDtype::F32, PlaneDtype::U16, PlaneDtype::U8}) {
    auto plane = encode_plane(src, v1::PLANE_KIND_VALIDITY, dtype);
    ASSERT_TRUE(plane.ok()) << plane.message();
    const auto &d = plane->descriptor;
    EXPECT_EQ(d.kind(), v1::PLANE_KIND_VALIDITY);
    EXPECT_EQ(d.dtype(), v1::PLANE_DTYPE_U8);
    EXPECT_EQ(d.scale(), 1.0);
    EXPECT_EQ(d.offset(), 0.0);
    EXPECT_EQ(d.byte_size(), 45u);
    EXPECT_EQ(plane->data, src.planes->validity.data()) << "no copy";
    const auto values = decode(*plane);
    for (std::size_t i = 0; i < values.size(); ++i)
      ASSERT_EQ(values[i], double(src.planes->validity.data()[i])) << i;
  }
}

TEST(PlaneEncoding, AConfidencePlaneTheFrameLacksNamesTheConfigKey) {
  PlaneSource src{random_planes(4, 4, 3), nullptr, 12};
  auto planes = std::make_shared<PolarPlanes>(*src.planes);
  planes->validity = ImageU8();
  planes->aolp_sigma = ImageF();
  src.planes = planes;
  for (auto kind : {v1::PLANE_KIND_VALIDITY, v1::PLANE_KIND_AOLP_SIGMA}) {
    auto plane = encode_plane(src, kind, PlaneDtype::F32);
    ASSERT_FALSE(plane.ok());
    EXPECT_NE(plane.message().find("it is computed only when [publish] planes lists"), std::string::npos)
        << plane.message();
  }
}

TEST(PlaneEncoding, SnapshotsGetTheConfidencePlanesTheConfigComputes) {
  const std::vector<v1::PlaneKind> base = {v1::PLANE_KIND_RAW, v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP,
                                           v1::PLANE_KIND_DOLP, v1::PLANE_KIND_S1,        v1::PLANE_KIND_S2};
  DaemonConfig config;
  EXPECT_EQ(snapshot_plane_kinds(config), base);
  config.publish.planes = {"intensity", "aolp_sigma"};
  auto sigma_only = base;
  sigma_only.push_back(v1::PLANE_KIND_AOLP_SIGMA);
  EXPECT_EQ(snapshot_plane_kinds(config), sigma_only);
  config.publish.planes = {"validity", "dolp", "aolp_sigma"};
  auto both = base;
  both.insert(both.end(), {v1::PLANE_KIND_VALIDITY, v1::PLANE_KIND_AOLP_SIGMA});
  EXPECT_EQ(snapshot_plane_kinds(config), both);
}

TEST(PlaneEncoding, PlanesOutliveTheFrameHolder) {
  PlaneSource src{random_planes(4, 4, 3), nullptr, 16};
  const float expected = src.planes->dolp.at(3, 2);
  auto plane = encode_plane(src, v1::PLANE_KIND_DOLP, PlaneDtype::F32);
  ASSERT_TRUE(plane.ok());
  std::weak_ptr<const PolarPlanes> watch = src.planes;
  src.planes.reset();
  EXPECT_FALSE(watch.expired()) << "the encoded plane must keep the frame alive";
  EXPECT_EQ(decode(*plane)[2 * 4 + 3], double(expected));
  plane = Status::error("drop");
  EXPECT_TRUE(watch.expired());
}

class QuantisedRoundTrip : public ::testing::TestWithParam<PlaneDtype> {};

TEST_P(QuantisedRoundTrip, DecodesWithinHalfAStep) {
  const PlaneDtype dtype = GetParam();
  PlaneSource src{random_planes(37, 11, 5), random_raw(37, 11, 12, 6), 12};
  for (auto kind : kAllKinds) {
    SCOPED_TRACE(plane_kind_name(kind));
    auto plane = encode_plane(src, kind, dtype);
    ASSERT_TRUE(plane.ok()) << plane.message();
    EXPECT_EQ(plane->descriptor.dtype(), wire_dtype(dtype));
    EXPECT_EQ(plane->bytes, 37u * 11u * dtype_bytes(dtype));
    EXPECT_EQ(plane->descriptor.byte_size(), plane->bytes);
    const auto s = plane_scale(kind, dtype, 12);
    EXPECT_EQ(plane->descriptor.scale(), s.scale);
    EXPECT_EQ(plane->descriptor.offset(), s.offset);
    const auto values = decode(*plane);
    const ImageF &image = source_image(src, kind);
    const double tolerance = s.scale * 0.5 * (1 + 1e-9) + 1e-12;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const double truth = image.data()[i];
      const double err = kind == v1::PLANE_KIND_AOLP ? angle_distance(values[i], truth) : std::abs(values[i] - truth);
      ASSERT_LE(err, tolerance) << "pixel " << i << " truth " << truth << " decoded " << values[i];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dtypes, QuantisedRoundTrip, ::testing::Values(PlaneDtype::U16, PlaneDtype::U8));

TEST(PlaneEncoding, RawU16CarriesTheSensorCodesExactly) {
  for (int bits : {8, 10, 12, 16}) {
    SCOPED_TRACE(bits);
    PlaneSource src{nullptr, random_raw(64, 3, bits, 7), bits};
    auto plane = encode_plane(src, v1::PLANE_KIND_RAW, PlaneDtype::U16);
    ASSERT_TRUE(plane.ok()) << plane.message();
    const auto *codes = static_cast<const std::uint16_t *>(plane->data);
    for (std::size_t i = 0; i < src.raw->size(); ++i)
      ASSERT_EQ(double(codes[i]), std::round(double(src.raw->data()[i]) * ((1 << bits) - 1))) << i;
  }
}

TEST(PlaneEncoding, IntegerCodesRoundClampAndWrap) {
  auto p = std::make_shared<PolarPlanes>();
  p->resize(6, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float s0[] = {-0.1f, 2.5f, 0.5f, nan, inf, 2.8f / 65535.0f};
  const float s1[] = {-1.5f, 1.5f, 0.5f, nan, -inf, 0.0f};
  const float half_step = float(kPi / 65536 / 2);
  const float aolp[] = {float(kPi / 4), float(-kPi / 2), float(kPi / 2) - 1e-7f,
                        float(-kPi / 2) - 0.4f * 2 * half_step, float(-kPi / 2) - 1.4f * 2 * half_step, nan};
  for (int x = 0; x < 6; ++x) {
    p->s0.at(x, 0) = s0[x];
    p->s1.at(x, 0) = s1[x];
    p->s2.at(x, 0) = s1[x];
    p->aolp.at(x, 0) = aolp[x];
    p->dolp.at(x, 0) = 0.5f;
  }
  PlaneSource src{p, nullptr, 16};
  auto codes16 = [&](v1::PlaneKind k) {
    auto e = encode_plane(src, k, PlaneDtype::U16);
    EXPECT_TRUE(e.ok());
    const auto *c = static_cast<const std::uint16_t *>(e->data);
    return std::vector<int>(c, c + 6);
  };
  // Clamped at both ends; NaN is written as the code of physical 0.
  EXPECT_EQ(codes16(v1::PLANE_KIND_INTENSITY), (std::vector<int>{0, 65535, 16384, 0, 65535, 1}));
  const auto s1_codes = codes16(v1::PLANE_KIND_S1);
  EXPECT_EQ(s1_codes[0], 0);
  EXPECT_EQ(s1_codes[1], 65535);
  EXPECT_EQ(s1_codes[2], 49151); // (0.5 + 1) * 65535 / 2 = 49151.25
  EXPECT_EQ(s1_codes[4], 0);
  EXPECT_LE(std::abs(s1_codes[5] - 32767.5), 0.5); // physical 0
  EXPECT_EQ(s1_codes[3], s1_codes[5]);
  // README example: u16 AoLP 49152 is pi/4; pi/2 wraps onto -pi/2 (code 0); slightly below
  // -pi/2 rounds to 0 or wraps to the top code.
  EXPECT_EQ(codes16(v1::PLANE_KIND_AOLP), (std::vector<int>{49152, 0, 0, 0, 65535, 32768}));

  auto u8 = encode_plane(src, v1::PLANE_KIND_AOLP, PlaneDtype::U8);
  ASSERT_TRUE(u8.ok());
  const auto *c8 = static_cast<const std::uint8_t *>(u8->data);
  EXPECT_EQ(int(c8[0]), 192);
  EXPECT_EQ(int(c8[1]), 0);
  EXPECT_EQ(int(c8[2]), 0);
}

TEST(PlaneEncoding, MissingOrBadInputIsAnErrorNamingThePlane) {
  PlaneSource no_raw{random_planes(4, 4, 8), nullptr, 12};
  auto r = encode_plane(no_raw, v1::PLANE_KIND_RAW, PlaneDtype::U16);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("'raw'"), std::string::npos) << r.message();

  PlaneSource empty{std::make_shared<PolarPlanes>(), nullptr, 12};
  auto e = encode_plane(empty, v1::PLANE_KIND_DOLP, PlaneDtype::F32);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("'dolp'"), std::string::npos) << e.message();

  PlaneSource nothing{};
  EXPECT_FALSE(encode_plane(nothing, v1::PLANE_KIND_INTENSITY, PlaneDtype::F32).ok());

  for (int bits : {0, 17}) {
    PlaneSource bad_bits{random_planes(2, 2, 9), random_raw(2, 2, 8, 9), bits};
    auto b = encode_plane(bad_bits, v1::PLANE_KIND_RAW, PlaneDtype::U16);
    ASSERT_FALSE(b.ok());
    EXPECT_NE(b.message().find("1..16"), std::string::npos) << b.message();
  }
  EXPECT_FALSE(encode_plane(no_raw, v1::PLANE_KIND_UNSPECIFIED, PlaneDtype::F32).ok());
  EXPECT_FALSE(encode_plane(no_raw, v1::PlaneKind(77), PlaneDtype::F32).ok());
}

TEST(PlaneEncoding, ZeroCopyMessageHoldsTheFrameUntilZeroMqReleasesIt) {
  PlaneSource src{random_planes(8, 8, 10), nullptr, 16};
  auto plane = encode_plane(src, v1::PLANE_KIND_INTENSITY, PlaneDtype::F32);
  ASSERT_TRUE(plane.ok());
  const long with_plane = src.planes.use_count();
  {
    zmq::message_t message = zero_copy_message(*plane);
    EXPECT_EQ(message.data(), src.planes->s0.data());
    EXPECT_EQ(message.size(), src.planes->s0.bytes());
    EXPECT_EQ(src.planes.use_count(), with_plane + 1);
    zmq::message_t copy;
    copy.copy(message); // ZeroMQ shares the content: still one reference for both
    EXPECT_EQ(copy.data(), message.data());
    EXPECT_EQ(src.planes.use_count(), with_plane + 1);
  }
  EXPECT_EQ(src.planes.use_count(), with_plane);
}

// -------------------------------------------------------------------- preview planes

TEST(PlaneEncoding, DownscaleRejectsBadFactorsAndMissingPlanes) {
  auto p = random_planes(8, 8, 11);
  for (int f : {0, 1, 3, 16, -2}) {
    auto r = downscale_planes(*p, f);
    ASSERT_FALSE(r.ok()) << f;
    EXPECT_NE(r.message().find("2, 4, 8"), std::string::npos) << r.message();
  }
  EXPECT_TRUE(valid_preview_factor(4));
  EXPECT_FALSE(downscale_planes(PolarPlanes{}, 2).ok());
}

TEST(PlaneEncoding, DownscaleIsABoxMeanWithPartialEdgeBlocks) {
  auto p = random_planes(5, 3, 12);
  auto r = downscale_planes(*p, 2);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->width(), 3);
  ASSERT_EQ(r->height(), 2);
  for (const ImageF *img : {&r->s0, &r->s1, &r->s2, &r->aolp, &r->dolp}) {
    EXPECT_EQ(img->width(), 3);
    EXPECT_EQ(img->height(), 2);
  }
  auto mean = [&](const ImageF &img, int x0, int y0, int x1, int y1) {
    double s = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        s += img.at(x, y);
    return s / ((x1 - x0) * (y1 - y0));
  };
  const int blocks[][4] = {{0, 0, 2, 2}, {2, 0, 4, 2}, {4, 0, 5, 2}, {0, 2, 2, 3}, {2, 2, 4, 3}, {4, 2, 5, 3}};
  for (const auto &b : blocks) {
    const int ox = b[0] / 2, oy = b[1] / 2;
    const double s0 = mean(p->s0, b[0], b[1], b[2], b[3]), s1 = mean(p->s1, b[0], b[1], b[2], b[3]),
                 s2 = mean(p->s2, b[0], b[1], b[2], b[3]);
    EXPECT_NEAR(r->s0.at(ox, oy), s0, 1e-6);
    EXPECT_NEAR(r->s1.at(ox, oy), s1, 1e-6);
    EXPECT_NEAR(r->s2.at(ox, oy), s2, 1e-6);
    EXPECT_NEAR(angle_distance(r->aolp.at(ox, oy), 0.5 * std::atan2(s2, s1)), 0, 1e-6);
    EXPECT_NEAR(r->dolp.at(ox, oy), std::min(1.0, std::hypot(s1, s2) / s0), 1e-6);
  }
}

TEST(PlaneEncoding, DownscaleAveragesAnglesAsDoubledAngleVectors) {
  // Two orientations 10° either side of vertical: the same edge, nearly. A mean of angles
  // would say horizontal (0); the doubled-angle mean says vertical (-pi/2).
  auto p = std::make_shared<PolarPlanes>();
  p->resize(4, 4);
  const double deg = kPi / 180;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const double a = ((x + y) % 2 ? 80 : -80) * deg;
      p->s0.at(x, y) = 1.0f;
      p->dolp.at(x, y) = 0.6f;
      p->aolp.at(x, y) = float(a);
      p->s1.at(x, y) = float(0.6 * std::cos(2 * a));
      p->s2.at(x, y) = float(0.6 * std::sin(2 * a));
    }
  for (bool with_stokes : {true, false}) {
    SCOPED_TRACE(with_stokes ? "from s1/s2" : "from aolp/dolp");
    PolarPlanes in = *p;
    if (!with_stokes) {
      in.s1 = ImageF();
      in.s2 = ImageF();
    }
    auto r = downscale_planes(in, 4);
    ASSERT_TRUE(r.ok()) << r.message();
    ASSERT_EQ(r->width(), 1);
    EXPECT_LT(angle_distance(r->aolp.at(0, 0), kPi / 2), 1e-4) << r->aolp.at(0, 0);
    EXPECT_GE(r->aolp.at(0, 0), float(-kPi / 2));
    EXPECT_LT(r->aolp.at(0, 0), float(kPi / 2));
    // |mean of (cos 160°, ±sin 160°)| * 0.6 = 0.6 cos 20°.
    EXPECT_NEAR(r->dolp.at(0, 0), 0.6 * std::cos(20 * deg), 1e-5);
    EXPECT_NEAR(r->s0.at(0, 0), 1.0, 1e-6);
  }
}

TEST(PlaneEncoding, DownscaleOfUnpolarizedOrCancellingLightHasZeroDolp) {
  auto p = std::make_shared<PolarPlanes>();
  p->resize(2, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      const double a = (x == y) ? 0.0 : kPi / 2 - 1e-9; // orthogonal orientations cancel
      p->s0.at(x, y) = 0.5f;
      p->dolp.at(x, y) = 1.0f;
      p->aolp.at(x, y) = float(a);
      p->s1.at(x, y) = float(0.5 * std::cos(2 * a));
      p->s2.at(x, y) = 0.0f;
    }
  auto r = downscale_planes(*p, 2);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->dolp.at(0, 0), 0.0, 1e-6);
  EXPECT_NEAR(r->s0.at(0, 0), 0.5, 1e-6);
}

} // namespace
