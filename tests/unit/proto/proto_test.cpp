// The polar.v1 wire schema: messages survive a serialise/parse round trip, the field
// numbers that published data depends on do not move, newer senders' fields and enum
// values are tolerated, and malformed bytes are rejected without crashing.
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/util/message_differencer.h>

#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"

namespace {

using google::protobuf::Descriptor;
using google::protobuf::EnumDescriptor;
using google::protobuf::util::MessageDifferencer;
namespace pv = polar::v1;

std::uint64_t dtype_bytes(pv::PlaneDtype dtype) {
  switch (dtype) {
  case pv::PLANE_DTYPE_F32: return 4;
  case pv::PLANE_DTYPE_U16: return 2;
  case pv::PLANE_DTYPE_U8: return 1;
  default: return 0;
  }
}

void add_plane(pv::FrameHeader &header, pv::PlaneKind kind, pv::PlaneDtype dtype, std::uint32_t width,
               std::uint32_t height, double scale, double offset) {
  pv::PlaneDescriptor *plane = header.add_planes();
  plane->set_kind(kind);
  plane->set_dtype(dtype);
  plane->set_width(width);
  plane->set_height(height);
  plane->set_scale(scale);
  plane->set_offset(offset);
  plane->set_byte_size(std::uint64_t(width) * height * dtype_bytes(dtype));
}

// A header with every field set to a distinct, non-default value.
pv::FrameHeader full_header() {
  pv::FrameHeader h;
  h.set_camera_serial("21345678");
  h.set_camera_vendor("FLIR");
  h.set_camera_model("Blackfly S BFS-PGE-51S5P");
  h.set_sequence(4'000'000'123ULL);
  h.set_frame_id(65'533);
  h.set_timestamp_ns(1'234'567'890'123ULL);
  h.set_host_timestamp_ns(1'712'345'678'901'234'567ULL);
  h.set_publisher_start_ns(1'712'345'000'000'000'000ULL);
  h.set_processing_latency_ns(7'654'321);
  h.set_exposure_us(12'500.25);
  h.set_gain_db(3.5);
  pv::Roi *roi = h.mutable_roi();
  roi->set_offset_x(13);
  roi->set_offset_y(8);
  roi->set_width(2432);
  roi->set_height(2040);
  roi->set_reverse_x(true);
  roi->set_reverse_y(false);
  pv::MosaicPhase *phase = h.mutable_mosaic_phase();
  phase->set_dx(1);
  phase->set_dy(0);
  phase->set_top_left(pv::FILTER_ANGLE_45);
  h.set_pixel_format("PolarizeMono12p");
  h.set_pixel_bits(12);
  pv::DemosaicInfo *demosaic = h.mutable_demosaic();
  demosaic->set_method("pfadn");
  demosaic->set_model_name("pfadn-imx250mzr");
  demosaic->set_model_version("1.2.0");
  demosaic->set_model_sha256(std::string(64, 'a'));
  demosaic->set_kernel_tier("avx2");
  demosaic->set_threads(6);
  h.set_decimation(1);
  pv::DropCounters *drops = h.mutable_drops();
  drops->set_incomplete_buffers(1);
  drops->set_buffer_timeouts(2);
  drops->set_buffer_underruns(3);
  drops->set_buffer_errors(4);
  drops->set_frame_id_gaps(5);
  drops->set_queue_full(6);
  drops->set_processing_errors(7);
  drops->set_publish_errors(8);
  const double pi = 3.14159265358979323846;
  add_plane(h, pv::PLANE_KIND_INTENSITY, pv::PLANE_DTYPE_F32, 2432, 2040, 1.0, 0.0);
  add_plane(h, pv::PLANE_KIND_AOLP, pv::PLANE_DTYPE_U16, 2432, 2040, pi / 65536.0, -pi / 2.0);
  add_plane(h, pv::PLANE_KIND_DOLP, pv::PLANE_DTYPE_U8, 2432, 2040, 1.0 / 255.0, 0.0);
  return h;
}

pv::Feature exposure_feature() {
  pv::Feature f;
  f.set_name("ExposureTime");
  f.mutable_value()->set_float_value(12'500.0);
  f.set_unit("us");
  f.set_writable(true);
  f.set_min(15.0);
  f.set_max(30'000'000.0);
  f.set_increment(1.0);
  return f;
}

template <typename Message> Message round_trip(const Message &in) {
  std::string bytes;
  EXPECT_TRUE(in.SerializeToString(&bytes));
  Message out;
  EXPECT_TRUE(out.ParseFromString(bytes)) << in.GetTypeName();
  return out;
}

template <typename Message> void expect_round_trip(const Message &in) {
  const Message out = round_trip(in);
  std::string diff;
  MessageDifferencer differencer;
  differencer.ReportDifferencesToString(&diff);
  EXPECT_TRUE(differencer.Compare(in, out)) << in.GetTypeName() << ": " << diff;
}

// Appends one field to hand-made wire bytes (what a newer schema's sender would write).
void append_varint(std::string &bytes, std::uint64_t value) {
  while (value >= 0x80) {
    bytes.push_back(char(std::uint8_t(value) | 0x80));
    value >>= 7;
  }
  bytes.push_back(char(value));
}
void append_tag(std::string &bytes, std::uint32_t field, std::uint32_t wire_type) {
  append_varint(bytes, (std::uint64_t(field) << 3) | wire_type);
}
void append_length_delimited(std::string &bytes, std::uint32_t field, const std::string &payload) {
  append_tag(bytes, field, 2);
  append_varint(bytes, payload.size());
  bytes += payload;
}
std::string bytes_of(std::initializer_list<int> values) {
  std::string s;
  for (int v : values)
    s.push_back(char(std::uint8_t(v)));
  return s;
}

// ------------------------------------------------------------------ field numbers

struct FieldNumber {
  const char *name;
  int number;
};

void expect_field_numbers(const Descriptor *message, const std::vector<FieldNumber> &expected) {
  for (const FieldNumber &f : expected) {
    const auto *field = message->FindFieldByName(f.name);
    ASSERT_NE(field, nullptr) << message->full_name() << "." << f.name << " is missing";
    EXPECT_EQ(field->number(), f.number) << message->full_name() << "." << f.name << " was renumbered";
  }
}

void expect_enum_values(const EnumDescriptor *e, const std::vector<FieldNumber> &expected) {
  for (const FieldNumber &v : expected) {
    const auto *value = e->FindValueByName(v.name);
    ASSERT_NE(value, nullptr) << e->full_name() << "." << v.name << " is missing";
    EXPECT_EQ(value->number(), v.number) << e->full_name() << "." << v.name << " was renumbered";
  }
}

void expect_growth_range_reserved(const Descriptor *message) {
  bool found = false;
  for (int i = 0; i < message->reserved_range_count(); ++i) {
    const auto *r = message->reserved_range(i); // [start, end)
    found |= r->start <= 900 && r->end >= 1000;
  }
  EXPECT_TRUE(found) << message->full_name() << " lost its reserved 900..999 range";
}

// Published data and other tools depend on these numbers: changing one is a new package
// version (polar.v2), never an edit here.
TEST(ProtoSchema, FrameFieldNumbersAreStable) {
  expect_field_numbers(pv::FrameHeader::descriptor(),
                       {{"camera_serial", 1}, {"camera_vendor", 2}, {"camera_model", 3},
                        {"sequence", 10}, {"frame_id", 11}, {"timestamp_ns", 12},
                        {"host_timestamp_ns", 13}, {"publisher_start_ns", 14},
                        {"processing_latency_ns", 15}, {"device_time", 16}, {"trigger", 17}, {"exposure_us", 20},
                        {"gain_db", 21},
                        {"roi", 22}, {"mosaic_phase", 23}, {"pixel_format", 24}, {"pixel_bits", 25},
                        {"demosaic", 40}, {"decimation", 41}, {"drops", 42}, {"planes", 60}});
  EXPECT_TRUE(pv::FrameHeader::descriptor()->FindFieldByName("planes")->is_repeated());
  expect_field_numbers(pv::PlaneDescriptor::descriptor(),
                       {{"kind", 1}, {"dtype", 2}, {"width", 3}, {"height", 4}, {"scale", 5},
                        {"offset", 6}, {"byte_size", 7}});
  expect_field_numbers(pv::Roi::descriptor(), {{"offset_x", 1}, {"offset_y", 2}, {"width", 3},
                                               {"height", 4}, {"reverse_x", 5}, {"reverse_y", 6}});
  expect_field_numbers(pv::MosaicPhase::descriptor(), {{"dx", 1}, {"dy", 2}, {"top_left", 3}});
  expect_field_numbers(pv::DeviceTime::descriptor(), {{"source", 1}, {"host_ns", 2}, {"uncertainty_ns", 3},
                                                      {"drift_ppm", 4}, {"resets", 5}, {"frames", 6}});
  expect_enum_values(pv::DeviceTime::Source_descriptor(),
                     {{"SOURCE_UNSPECIFIED", 0}, {"SOURCE_ARRIVAL_FIT", 1}});
  expect_enum_values(pv::PlaneKind_descriptor(),
                     {{"PLANE_KIND_UNSPECIFIED", 0}, {"PLANE_KIND_INTENSITY", 1}, {"PLANE_KIND_AOLP", 2},
                      {"PLANE_KIND_DOLP", 3}, {"PLANE_KIND_S1", 4}, {"PLANE_KIND_S2", 5},
                      {"PLANE_KIND_RAW", 6}});
  expect_enum_values(pv::PlaneDtype_descriptor(), {{"PLANE_DTYPE_UNSPECIFIED", 0}, {"PLANE_DTYPE_F32", 1},
                                                   {"PLANE_DTYPE_U16", 2}, {"PLANE_DTYPE_U8", 3}});
  expect_enum_values(pv::FilterAngle_descriptor(),
                     {{"FILTER_ANGLE_UNSPECIFIED", 0}, {"FILTER_ANGLE_0", 1}, {"FILTER_ANGLE_45", 2},
                      {"FILTER_ANGLE_90", 3}, {"FILTER_ANGLE_135", 4}});
  expect_growth_range_reserved(pv::FrameHeader::descriptor());
  expect_growth_range_reserved(pv::PlaneDescriptor::descriptor());
  expect_growth_range_reserved(pv::DropCounters::descriptor());
}

TEST(ProtoSchema, ControlFieldNumbersAreStable) {
  expect_field_numbers(pv::Request::descriptor(),
                       {{"request_id", 1}, {"client", 2}, {"status", 10}, {"snapshot", 11},
                        {"get_feature", 12}, {"set_feature", 13}, {"reload_config", 14},
                        {"start_recording", 15}, {"stop_recording", 16}, {"trigger", 17}});
  expect_field_numbers(pv::TriggerRequest::descriptor(),
                       {{"planes", 1}, {"timeout_ms", 2}, {"at_host_ns", 3}, {"trigger_id", 4}, {"header_only", 5}});
  expect_field_numbers(pv::Reply::descriptor(),
                       {{"request_id", 1}, {"error", 2}, {"status", 10}, {"snapshot", 11},
                        {"get_feature", 12}, {"set_feature", 13}, {"reload_config", 14},
                        {"start_recording", 15}, {"stop_recording", 16}});
  expect_field_numbers(pv::FeatureValue::descriptor(),
                       {{"int_value", 1}, {"float_value", 2}, {"bool_value", 3}, {"string_value", 4}});
  expect_enum_values(pv::ErrorCode_descriptor(),
                     {{"ERROR_CODE_UNSPECIFIED", 0}, {"ERROR_CODE_BAD_REQUEST", 1},
                      {"ERROR_CODE_UNKNOWN_FEATURE", 2}, {"ERROR_CODE_INVALID_VALUE", 3},
                      {"ERROR_CODE_BUSY", 4}, {"ERROR_CODE_TIMEOUT", 5}, {"ERROR_CODE_INTERNAL", 6},
                      {"ERROR_CODE_UNSUPPORTED", 7}, {"ERROR_CODE_UNAVAILABLE", 8},
                      {"ERROR_CODE_READ_ONLY", 9}, {"ERROR_CODE_PERMISSION_DENIED", 10},
                      {"ERROR_CODE_FAILED_PRECONDITION", 11}});
  expect_field_numbers(pv::StatusReply::descriptor(),
                       {{"device_clock", 12}, {"trigger", 13}, {"ptp", 14}, {"worker_crashes", 34}, {"worker_restarts", 35}, {"security", 36},
                        {"overload", 37}, {"processing", 38}, {"recording", 39}});
  expect_field_numbers(pv::SecurityStats::descriptor(),
                       {{"mechanism", 1}, {"insecure_remote", 2}, {"authorized_keys", 3}, {"subscribe_denied", 4},
                        {"control_denied", 5}, {"requests_denied", 6}, {"subscribers", 7},
                        {"handshakes_failed", 8}});
  expect_field_numbers(pv::Subscriber::descriptor(), {{"key_name", 1}, {"role", 2}, {"peer_address", 3}});
  expect_enum_values(pv::CameraState_descriptor(),
                     {{"CAMERA_STATE_UNSPECIFIED", 0}, {"CAMERA_STATE_IDLE", 1}, {"CAMERA_STATE_OPENED", 2},
                      {"CAMERA_STATE_STREAMING", 3}, {"CAMERA_STATE_LOST", 4},
                      {"CAMERA_STATE_REOPENING", 5}});
  // The request kinds and their replies are one oneof each, so exactly one can be set.
  ASSERT_EQ(pv::Request::descriptor()->oneof_decl_count(), 1);
  EXPECT_EQ(pv::Request::descriptor()->oneof_decl(0)->field_count(), 8);
  ASSERT_EQ(pv::Reply::descriptor()->oneof_decl_count(), 1);
  // error + 7 replies: a trigger is answered with `snapshot`
  EXPECT_EQ(pv::Reply::descriptor()->oneof_decl(0)->field_count(), 8);
  expect_growth_range_reserved(pv::Request::descriptor());
  expect_growth_range_reserved(pv::Reply::descriptor());
  expect_growth_range_reserved(pv::StatusReply::descriptor());
}

// ------------------------------------------------------------------ round trips

TEST(ProtoRoundTrip, FrameHeaderWithPlanes) {
  const pv::FrameHeader in = full_header();
  expect_round_trip(in);

  const pv::FrameHeader out = round_trip(in);
  EXPECT_EQ(out.camera_serial(), "21345678");
  EXPECT_EQ(out.sequence(), 4'000'000'123ULL);
  EXPECT_EQ(out.host_timestamp_ns(), 1'712'345'678'901'234'567ULL);
  EXPECT_TRUE(out.roi().reverse_x());
  EXPECT_EQ(out.mosaic_phase().top_left(), pv::FILTER_ANGLE_45);
  ASSERT_EQ(out.planes_size(), 3);
  // Descriptors keep the order of the plane parts they describe.
  EXPECT_EQ(out.planes(0).kind(), pv::PLANE_KIND_INTENSITY);
  EXPECT_EQ(out.planes(1).kind(), pv::PLANE_KIND_AOLP);
  EXPECT_EQ(out.planes(2).kind(), pv::PLANE_KIND_DOLP);
  EXPECT_EQ(out.planes(1).dtype(), pv::PLANE_DTYPE_U16);
  EXPECT_EQ(out.planes(1).byte_size(), 2432ULL * 2040 * 2);
  // Doubles travel bit-exactly, so u16 AoLP dequantises the same on every receiver.
  EXPECT_EQ(out.planes(1).scale(), in.planes(1).scale());
  EXPECT_EQ(out.planes(1).offset(), in.planes(1).offset());
}

TEST(ProtoRoundTrip, DefaultHeaderIsEmptyOnTheWire) {
  // proto3 writes nothing for defaults: the publisher must set scale explicitly (0 is malformed).
  pv::FrameHeader empty;
  EXPECT_EQ(empty.ByteSizeLong(), 0u);
  pv::PlaneDescriptor plane;
  EXPECT_EQ(plane.scale(), 0.0);
}

TEST(ProtoRoundTrip, EveryRequestKind) {
  pv::Request status;
  status.set_request_id(1);
  status.set_client("polarctl status");
  status.mutable_status();
  expect_round_trip(status);
  EXPECT_EQ(round_trip(status).body_case(), pv::Request::kStatus);

  pv::Request snapshot;
  snapshot.set_request_id(2);
  snapshot.mutable_snapshot()->add_planes(pv::PLANE_KIND_RAW);
  snapshot.mutable_snapshot()->add_planes(pv::PLANE_KIND_AOLP);
  snapshot.mutable_snapshot()->set_timeout_ms(1500);
  expect_round_trip(snapshot);
  EXPECT_EQ(round_trip(snapshot).snapshot().planes(1), pv::PLANE_KIND_AOLP);

  pv::Request get;
  get.set_request_id(3);
  get.mutable_get_feature()->add_names("ExposureTime");
  get.mutable_get_feature()->add_names("DeviceTemperature");
  expect_round_trip(get);

  // One SetFeature per value type: the type survives the trip, not just the value.
  const std::vector<std::pair<std::string, pv::FeatureValue>> values = [] {
    std::vector<std::pair<std::string, pv::FeatureValue>> v(4);
    v[0].first = "Width";
    v[0].second.set_int_value(-2448);
    v[1].first = "ExposureTime";
    v[1].second.set_float_value(1e-3);
    v[2].first = "ReverseX";
    v[2].second.set_bool_value(false); // false is the default: still set, the oneof says so
    v[3].first = "ExposureAuto";
    v[3].second.set_string_value("Continuous");
    return v;
  }();
  const pv::FeatureValue::ValueCase expected_case[] = {pv::FeatureValue::kIntValue, pv::FeatureValue::kFloatValue,
                                                       pv::FeatureValue::kBoolValue, pv::FeatureValue::kStringValue};
  for (std::size_t i = 0; i < values.size(); ++i) {
    pv::Request set;
    set.set_request_id(10 + i);
    set.mutable_set_feature()->set_name(values[i].first);
    *set.mutable_set_feature()->mutable_value() = values[i].second;
    expect_round_trip(set);
    EXPECT_EQ(round_trip(set).set_feature().value().value_case(), expected_case[i]) << values[i].first;
  }

  pv::Request reload;
  reload.set_request_id(20);
  reload.mutable_reload_config()->set_dry_run(true);
  expect_round_trip(reload);
  EXPECT_EQ(round_trip(reload).body_case(), pv::Request::kReloadConfig);
}

TEST(ProtoRoundTrip, EveryReplyKind) {
  pv::Reply error;
  error.set_request_id(3);
  error.mutable_error()->set_code(pv::ERROR_CODE_UNKNOWN_FEATURE);
  error.mutable_error()->set_field("ExposureTim");
  error.mutable_error()->set_message("unknown feature 'ExposureTim'");
  expect_round_trip(error);
  EXPECT_EQ(round_trip(error).result_case(), pv::Reply::kError);

  pv::Reply status;
  status.set_request_id(1);
  pv::StatusReply *s = status.mutable_status();
  s->set_state(pv::CAMERA_STATE_STREAMING);
  s->set_state_since_ns(1'712'345'000'000'000'000ULL);
  s->set_uptime_s(3600.5);
  s->set_daemon_version("0.1.0");
  s->mutable_camera()->set_serial("21345678");
  s->mutable_camera()->set_sensor_width(2448);
  s->set_fps_in(74.9);
  s->set_fps_out(74.8);
  s->set_frames_received(269'640);
  s->mutable_drops()->set_incomplete_buffers(17);
  s->mutable_latency()->set_p50_ns(9'000'000);
  s->mutable_latency()->set_p90_ns(11'000'000);
  s->mutable_latency()->set_p99_ns(15'000'000);
  s->mutable_latency()->set_samples(512);
  s->set_queue_depth(2);
  s->set_queue_capacity(8);
  s->mutable_demosaic()->set_kernel_tier("avx512");
  s->mutable_config()->set_publish_endpoint("tcp://127.0.0.1:40123");
  s->mutable_config()->add_planes(pv::PLANE_KIND_INTENSITY);
  s->mutable_config()->set_dtype(pv::PLANE_DTYPE_U16);
  pv::ConfigSummary::ConfigEntry *entry = s->mutable_config()->add_entries();
  entry->set_section("demosaic");
  entry->set_key("method");
  entry->set_value("pfadn");
  s->add_topics("21345678/polar");
  expect_round_trip(status);
  // Without a temperature sensor the field is absent, which is not the same as 0 °C.
  EXPECT_FALSE(round_trip(status).status().has_camera_temperature_c());
  s->set_camera_temperature_c(0.0);
  EXPECT_TRUE(round_trip(status).status().has_camera_temperature_c());
  EXPECT_EQ(round_trip(status).status().camera_temperature_c(), 0.0);

  pv::Reply snapshot;
  snapshot.set_request_id(2);
  *snapshot.mutable_snapshot()->mutable_header() = full_header();
  expect_round_trip(snapshot);
  EXPECT_EQ(round_trip(snapshot).snapshot().header().planes_size(), 3);

  pv::Reply get;
  get.set_request_id(3);
  *get.mutable_get_feature()->add_features() = exposure_feature();
  pv::Feature *mode = get.mutable_get_feature()->add_features();
  mode->set_name("ExposureAuto");
  mode->mutable_value()->set_string_value("Off");
  mode->add_enum_entries("Off");
  mode->add_enum_entries("Once");
  mode->add_enum_entries("Continuous");
  expect_round_trip(get);
  const pv::Reply get_out = round_trip(get);
  EXPECT_TRUE(get_out.get_feature().features(0).has_min());
  EXPECT_FALSE(get_out.get_feature().features(1).has_min()); // bounds absent for an enumeration

  pv::Reply set;
  set.set_request_id(4);
  *set.mutable_set_feature()->mutable_feature() = exposure_feature();
  expect_round_trip(set);

  pv::Reply reload;
  reload.set_request_id(5);
  reload.mutable_reload_config()->set_applied(true);
  reload.mutable_reload_config()->add_changed_keys("publish.dtype");
  reload.mutable_reload_config()->add_warnings("model= unchanged");
  reload.mutable_reload_config()->mutable_config()->set_dtype(pv::PLANE_DTYPE_U8);
  expect_round_trip(reload);
}

TEST(ProtoRoundTrip, ReplyCarriesOneResultOnly) {
  pv::Reply reply;
  reply.mutable_error()->set_code(pv::ERROR_CODE_BUSY);
  reply.mutable_status()->set_state(pv::CAMERA_STATE_IDLE);
  EXPECT_EQ(reply.result_case(), pv::Reply::kStatus);
  EXPECT_FALSE(reply.has_error());
  EXPECT_EQ(round_trip(reply).result_case(), pv::Reply::kStatus);
}

// ------------------------------------------------------------------ newer senders

TEST(ProtoCompatibility, UnknownFieldsAreKeptAndIgnored) {
  const pv::FrameHeader original = full_header();
  std::string bytes;
  ASSERT_TRUE(original.SerializeToString(&bytes));
  // What a later v1 revision might add: a varint, a nested message, a fixed64, a float.
  append_tag(bytes, 43, 0);
  append_varint(bytes, 99);
  append_length_delimited(bytes, 61, bytes_of({0x08, 0x01, 0x12, 0x01, 'x'}));
  append_tag(bytes, 70, 1);
  bytes += std::string(8, '\x5a');
  append_tag(bytes, 950, 5);
  bytes += std::string(4, '\x11');

  pv::FrameHeader parsed;
  ASSERT_TRUE(parsed.ParseFromString(bytes));
  EXPECT_EQ(parsed.GetReflection()->GetUnknownFields(parsed).field_count(), 4);
  // Known fields are untouched: without the unknown ones it is the original message.
  pv::FrameHeader known_only = parsed;
  known_only.DiscardUnknownFields();
  MessageDifferencer differencer;
  std::string diff;
  differencer.ReportDifferencesToString(&diff);
  EXPECT_TRUE(differencer.Compare(original, known_only)) << diff;
  EXPECT_EQ(parsed.sequence(), original.sequence());
  ASSERT_EQ(parsed.planes_size(), 3);
  // A relay that re-serialises the header passes the newer fields on.
  std::string relayed;
  ASSERT_TRUE(parsed.SerializeToString(&relayed));
  EXPECT_EQ(relayed.size(), bytes.size());
}

TEST(ProtoCompatibility, UnknownFieldInsidePlaneDescriptor) {
  pv::PlaneDescriptor plane;
  plane.set_kind(pv::PLANE_KIND_DOLP);
  plane.set_dtype(pv::PLANE_DTYPE_F32);
  plane.set_width(4);
  plane.set_height(2);
  plane.set_scale(1.0);
  plane.set_byte_size(32);
  std::string plane_bytes;
  ASSERT_TRUE(plane.SerializeToString(&plane_bytes));
  append_tag(plane_bytes, 8, 0); // e.g. a future row stride
  append_varint(plane_bytes, 64);

  std::string header_bytes;
  pv::FrameHeader header;
  header.set_sequence(5);
  ASSERT_TRUE(header.SerializeToString(&header_bytes));
  append_length_delimited(header_bytes, 60, plane_bytes);

  pv::FrameHeader parsed;
  ASSERT_TRUE(parsed.ParseFromString(header_bytes));
  ASSERT_EQ(parsed.planes_size(), 1);
  EXPECT_EQ(parsed.planes(0).byte_size(), 32u);
  EXPECT_EQ(parsed.planes(0).kind(), pv::PLANE_KIND_DOLP);
  EXPECT_EQ(parsed.sequence(), 5u);
}

TEST(ProtoCompatibility, UnknownEnumValueIsKeptSoThePlaneCanBeSkipped) {
  // A newer plane kind (say 42): proto3 enums are open, the number survives and
  // byte_size still says how many bytes to skip.
  std::string bytes;
  append_tag(bytes, 1, 0);
  append_varint(bytes, 42);
  append_tag(bytes, 2, 0);
  append_varint(bytes, pv::PLANE_DTYPE_U16);
  append_tag(bytes, 7, 0);
  append_varint(bytes, 1000);
  pv::PlaneDescriptor plane;
  ASSERT_TRUE(plane.ParseFromString(bytes));
  EXPECT_EQ(int(plane.kind()), 42);
  EXPECT_FALSE(pv::PlaneKind_IsValid(plane.kind()));
  EXPECT_EQ(plane.byte_size(), 1000u);
}

TEST(ProtoCompatibility, UnknownRequestKindParsesWithNoBody) {
  // A newer client's request kind (field 18 of the oneof, the first free one): the server
  // sees no body and answers UNSUPPORTED with the request id.
  std::string bytes;
  append_tag(bytes, 1, 0);
  append_varint(bytes, 77);
  append_length_delimited(bytes, 18, bytes_of({0x08, 0x01}));
  pv::Request request;
  ASSERT_TRUE(request.ParseFromString(bytes));
  EXPECT_EQ(request.request_id(), 77u);
  EXPECT_EQ(request.body_case(), pv::Request::BODY_NOT_SET);
}

// ------------------------------------------------------------------ malformed input

struct Garbage {
  const char *what;
  std::string bytes;
};

std::vector<Garbage> malformed_inputs() {
  std::string header;
  EXPECT_TRUE(full_header().SerializeToString(&header));
  std::vector<Garbage> g;
  g.push_back({"wire type 6", bytes_of({0x0e, 0x00})});
  g.push_back({"wire type 7", bytes_of({0x0f, 0x00})});
  g.push_back({"field number 0", bytes_of({0x00, 0x01})});
  g.push_back({"end-group without start", bytes_of({0x0c})});
  g.push_back({"length past the end", bytes_of({0x0a, 0x10, 'a', 'b'})});
  g.push_back({"varint longer than 10 bytes",
               bytes_of({0x50, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01})});
  g.push_back({"tag cut in the middle", bytes_of({0x80})});
  g.push_back({"fixed64 cut short", bytes_of({0x29, 0x01, 0x02, 0x03})});
  // A real header cut inside camera_serial (field 1 comes first: tag, length, then text).
  g.push_back({"header truncated inside a string", header.substr(0, 4)});
  g.push_back({"header missing its last byte", header.substr(0, header.size() - 1)});
  g.push_back({"text instead of protobuf", std::string("GET /status HTTP/1.1\r\n\r\n")});
  return g;
}

TEST(ProtoMalformed, GarbageBytesFailCleanly) {
  google::protobuf::LogSilencer quiet;
  const std::vector<Garbage> inputs = malformed_inputs();
  for (const Garbage &g : inputs) {
    pv::FrameHeader header;
    EXPECT_FALSE(header.ParseFromString(g.bytes)) << "FrameHeader accepted " << g.what;
    pv::Request request;
    EXPECT_FALSE(request.ParseFromString(g.bytes)) << "Request accepted " << g.what;
    pv::Reply reply;
    EXPECT_FALSE(reply.ParseFromString(g.bytes)) << "Reply accepted " << g.what;
  }
}

TEST(ProtoMalformed, InvalidUtf8InAStringFieldFails) {
  google::protobuf::LogSilencer quiet; // the parser logs the bad field by design
  const std::string bad_text = bytes_of({0xc3, 0x28});
  std::string header_bytes; // camera_serial = field 1
  append_length_delimited(header_bytes, 1, bad_text);
  pv::FrameHeader header;
  EXPECT_FALSE(header.ParseFromString(header_bytes));
  std::string request_bytes; // client = field 2
  append_length_delimited(request_bytes, 2, bad_text);
  pv::Request request;
  EXPECT_FALSE(request.ParseFromString(request_bytes));
  std::string error_bytes; // Reply.error.message, one level down
  append_length_delimited(error_bytes, 2, bad_text);
  std::string reply_bytes;
  append_length_delimited(reply_bytes, 2, error_bytes);
  pv::Reply reply;
  EXPECT_FALSE(reply.ParseFromString(reply_bytes));
}

TEST(ProtoMalformed, MessageIsReusableAfterAFailedParse) {
  google::protobuf::LogSilencer quiet;
  pv::FrameHeader header;
  for (const Garbage &g : malformed_inputs())
    EXPECT_FALSE(header.ParseFromString(g.bytes)) << g.what;
  std::string good;
  ASSERT_TRUE(full_header().SerializeToString(&good));
  ASSERT_TRUE(header.ParseFromString(good));
  EXPECT_TRUE(MessageDifferencer::Equals(header, full_header()));
}

TEST(ProtoMalformed, RandomBytesNeverCrashTheParser) {
  google::protobuf::LogSilencer quiet;
  std::mt19937 rng(20240521);
  int rejected = 0;
  constexpr int kTrials = 3000;
  for (int trial = 0; trial < kTrials; ++trial) {
    std::string bytes(1 + rng() % 256, '\0');
    for (char &c : bytes)
      c = char(rng() & 0xff);
    pv::Reply reply;
    if (!reply.ParseFromString(bytes)) {
      ++rejected;
      continue;
    }
    // Whatever parsed must serialise and parse back to the same message.
    std::string again;
    ASSERT_TRUE(reply.SerializeToString(&again)) << "trial " << trial;
    pv::Reply reparsed;
    ASSERT_TRUE(reparsed.ParseFromString(again)) << "trial " << trial;
    EXPECT_TRUE(MessageDifferencer::Equals(reply, reparsed)) << "trial " << trial;
  }
  // Random bytes are almost never a valid message; a parser that accepts them all is broken.
  EXPECT_GT(rejected, kTrials * 9 / 10);
}

} // namespace
