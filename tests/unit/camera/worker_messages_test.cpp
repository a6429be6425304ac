// The camera worker protocol's checks (camera/worker_messages.h): every refusal of the
// decoder and of FrameAcceptor, and round trips of what both sides send.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "camera/worker_messages.h"
#include "core/pixel_format.h"
#include "polar/v1/camera_worker.pb.h"

namespace polar::camera {
namespace {

namespace pb = polar::v1::worker;

std::vector<std::uint8_t> bytes_of(const std::string &s) { return {s.begin(), s.end()}; }
std::vector<std::uint8_t> bytes_of(const pb::FromWorker &m) { return bytes_of(m.SerializeAsString()); }

// A valid 320x240 Mono12p frame message.
pb::FromWorker frame_message(std::uint64_t id = 7, std::uint32_t slot = 1) {
  pb::FromWorker m;
  pb::Frame &f = *m.mutable_frame();
  f.set_ring(1);
  f.set_slot(slot);
  f.set_frame_id(id);
  f.set_session(1);
  pb::Geometry &g = *f.mutable_geometry();
  g.set_width(320);
  g.set_height(240);
  g.set_offset_x(3);
  g.set_offset_y(2);
  g.set_pixel_format("Mono12p");
  f.set_bytes(320 * 240 * 12 / 8);
  return m;
}

std::string refusal(const pb::FromWorker &m) {
  Result<WorkerMessage> r = decode_worker_message(bytes_of(m));
  return r ? std::string("(accepted)") : r.message();
}

#define EXPECT_REFUSED(message, text)                                                                                  \
  do {                                                                                                                 \
    const std::string why = refusal(message);                                                                          \
    EXPECT_NE(why.find(text), std::string::npos) << why;                                                               \
  } while (0)

TEST(WorkerMessages, AValidFrameDecodesWithThePhaseComputedHere) {
  Result<WorkerMessage> r = decode_worker_message(bytes_of(frame_message()));
  ASSERT_TRUE(r) << r.message();
  const auto &f = std::get<WorkerFrame>(*r);
  EXPECT_EQ(f.frame_id, 7u);
  EXPECT_EQ(f.geometry.width, 320);
  EXPECT_EQ(f.geometry.format->name, "Mono12p");
  EXPECT_EQ(f.geometry.phase, MosaicPhase::for_region(3, 2, 320, 240));
  EXPECT_EQ(f.bytes, image_bytes(*f.geometry.format, 320, 240));
}

TEST(WorkerMessages, RefusesMalformedDatagrams) {
  EXPECT_NE(decode_worker_message(std::vector<std::uint8_t>(kMaxWorkerMessageBytes + 1, 0)).message().find(
                "65537 bytes; at most 65536"),
            std::string::npos);
  const std::vector<std::uint8_t> junk = {0xff, 0xff, 0xff, 0xff, 0x0f};
  EXPECT_NE(decode_worker_message(junk).message().find("not a FromWorker message"), std::string::npos);
  EXPECT_NE(decode_worker_message({}).message().find("without a body"), std::string::npos);
  // The crafted GVSP datagram of issue 22 is no valid worker message either.
  const std::vector<std::uint8_t> gvsp = {0x00, 0x00, 0x00, 0x00, 0x82, 0x00, 0x00, 0x00, 0x00, 0x00,
                                          0x00, 0x00, 0x00, 0x00, 0x00, 0x05, 0xd5, 0x03, 0x3c, 0x2a};
  EXPECT_FALSE(decode_worker_message(gvsp).ok());
}

TEST(WorkerMessages, RefusesFramesThatDoNotAddUp) {
  pb::FromWorker m = frame_message();
  m.mutable_frame()->set_bytes(320 * 240 * 2);
  EXPECT_REFUSED(m, "frame bytes=153600, but 320x240 Mono12p is 115200 bytes");

  m = frame_message();
  m.mutable_frame()->mutable_geometry()->set_pixel_format("RGB8");
  EXPECT_REFUSED(m, "pixel_format 'RGB8' is not one of");

  m = frame_message();
  m.mutable_frame()->mutable_geometry()->set_width(16386);
  EXPECT_REFUSED(m, "geometry width=16386 is outside 2..16384");
  m = frame_message();
  m.mutable_frame()->mutable_geometry()->set_height(0);
  EXPECT_REFUSED(m, "geometry height=0 is outside 2..16384");
  m = frame_message();
  m.mutable_frame()->mutable_geometry()->set_offset_x(-1);
  EXPECT_REFUSED(m, "geometry offset_x=-1 is outside 0..16384");
  m = frame_message();
  m.mutable_frame()->mutable_geometry()->set_width(321);
  EXPECT_REFUSED(m, "321x240 has an odd side");

  m = frame_message(0);
  EXPECT_REFUSED(m, "frame_id 0");

  m = frame_message();
  m.mutable_frame()->set_session(0);
  EXPECT_REFUSED(m, "frame session=0 is outside 1..4294967296");
  m.mutable_frame()->set_session(~std::uint64_t(0));
  EXPECT_REFUSED(m, "frame session=18446744073709551615 is outside");
}

TEST(WorkerMessages, RefusesOutOfRangeFieldsOfTheOtherMessages) {
  pb::FromWorker m;
  m.mutable_ring()->set_slots(0);
  m.mutable_ring()->set_slot_bytes(100);
  EXPECT_REFUSED(m, "ring slots=0 is outside 1..64");
  m.mutable_ring()->set_slots(65);
  EXPECT_REFUSED(m, "ring slots=65 is outside 1..64");
  m.mutable_ring()->set_slots(4);
  m.mutable_ring()->set_slot_bytes((std::uint64_t(128) << 20) + 1);
  EXPECT_REFUSED(m, "ring slot_bytes=134217729 is outside 1..134217728");

  m.Clear();
  m.mutable_state()->set_from_state(1);
  m.mutable_state()->set_to_state(9);
  EXPECT_REFUSED(m, "state to_state=9 is not a camera state (0..4)");

  m.Clear();
  m.mutable_status()->set_state(5);
  EXPECT_REFUSED(m, "status state=5 is not a camera state");
  m.mutable_status()->set_state(2);
  m.mutable_status()->set_session((std::uint64_t(1) << 32) + 1);
  EXPECT_REFUSED(m, "status session=4294967297 is outside 0..4294967296");
  m.mutable_status()->set_session(1);
  m.mutable_status()->set_state(2);
  m.mutable_status()->mutable_geometry()->set_pixel_format("Mono12p");
  m.mutable_status()->mutable_geometry()->set_width(7);
  m.mutable_status()->mutable_geometry()->set_height(2);
  EXPECT_REFUSED(m, "7x2 has an odd side");
  m.mutable_status()->clear_geometry();
  m.mutable_status()->set_last_error(std::string(5000, 'x'));
  EXPECT_REFUSED(m, "status last_error is 5000 bytes; at most 4096");

  m.Clear();
  m.mutable_log()->set_level(4);
  EXPECT_REFUSED(m, "log level=4 is outside 0..3");
  m.mutable_log()->set_level(1);
  m.mutable_log()->set_text(std::string(4097, 'y'));
  EXPECT_REFUSED(m, "log text is 4097 bytes");
  // Control characters cannot forge a second log line.
  m.mutable_log()->set_text("camera lost\n<3>polard: forged\x1b[2J");
  Result<WorkerMessage> line = decode_worker_message(bytes_of(m));
  ASSERT_TRUE(line) << line.message();
  EXPECT_EQ(std::get<WorkerLog>(*line).text, "camera lost?<3>polard: forged?[2J");
  // Not UTF-8: accepted as bytes (protobuf logs nothing), shown as they are.
  m.mutable_log()->set_text("\xff\xfe");
  EXPECT_TRUE(decode_worker_message(bytes_of(m)).ok());

  m.Clear();
  m.mutable_reply()->set_id(1);
  m.mutable_reply()->mutable_error()->set_code(6);
  EXPECT_REFUSED(m, "reply error code=6 is not a feature error code (0..5)");
  m.mutable_reply()->clear_error();
  m.mutable_reply()->add_values()->set_name("Gain");
  EXPECT_REFUSED(m, "reply value has no value");
}

WorkerFrame decoded(std::uint64_t id, std::uint32_t slot = 0, std::uint64_t session = 1) {
  pb::FromWorker m = frame_message(id, slot);
  m.mutable_frame()->set_session(session);
  return std::get<WorkerFrame>(*decode_worker_message(bytes_of(m)));
}

const WorkerRing kRing{1, 4, 320 * 240 * 2};

TEST(FrameAcceptor, BreachesOfTheRingAreProtocolErrors) {
  FrameAcceptor a;
  FrameVerdict v = a.accept(decoded(5));
  EXPECT_EQ(v.kind, FrameVerdict::ProtocolError);
  EXPECT_NE(v.message.find("frame before any ring"), std::string::npos) << v.message;

  a.set_ring(kRing);
  WorkerFrame f = decoded(5);
  f.ring = 2;
  v = a.accept(f);
  EXPECT_EQ(v.kind, FrameVerdict::ProtocolError);
  EXPECT_NE(v.message.find("frame in ring 2; the current ring is 1"), std::string::npos) << v.message;

  v = a.accept(decoded(5, 4));
  EXPECT_EQ(v.kind, FrameVerdict::ProtocolError);
  EXPECT_NE(v.message.find("frame slot=4 is outside 0..3"), std::string::npos) << v.message;

  a.set_ring({1, 4, 1000});
  v = a.accept(decoded(5));
  EXPECT_EQ(v.kind, FrameVerdict::ProtocolError);
  EXPECT_NE(v.message.find("frame bytes=115200 exceed the slot size 1000"), std::string::npos) << v.message;

  a.set_ring(kRing);
  EXPECT_EQ(a.accept(decoded(5, 0, 2)).kind, FrameVerdict::Accepted);
  v = a.accept(decoded(6, 0, 1));
  EXPECT_EQ(v.kind, FrameVerdict::ProtocolError);
  EXPECT_NE(v.message.find("frame of session 1 after session 2"), std::string::npos) << v.message;
}

TEST(FrameAcceptor, FrameIdsMoveForwardWithinASessionAndWrap) {
  FrameAcceptor a;
  a.set_ring(kRing);
  EXPECT_EQ(a.accept(decoded(65534)).kind, FrameVerdict::Accepted);
  EXPECT_TRUE(a.new_session());
  EXPECT_EQ(a.accept(decoded(65535)).kind, FrameVerdict::Accepted);
  EXPECT_FALSE(a.new_session());
  EXPECT_EQ(a.accept(decoded(1)).kind, FrameVerdict::Accepted) << "16-bit block ids wrap from 65535 to 1";
  EXPECT_EQ(a.accept(decoded(3)).kind, FrameVerdict::Accepted) << "a lost frame leaves a gap";

  FrameVerdict v = a.accept(decoded(3));
  EXPECT_EQ(v.kind, FrameVerdict::Refused);
  EXPECT_NE(v.message.find("frame id 3 again (session 1)"), std::string::npos) << v.message;
  v = a.accept(decoded(2));
  EXPECT_EQ(v.kind, FrameVerdict::Refused);
  EXPECT_NE(v.message.find("frame id 2 is not ahead of 3"), std::string::npos) << v.message;
  // More than half the period ahead is behind.
  v = a.accept(decoded(3 + 32768));
  EXPECT_EQ(v.kind, FrameVerdict::Refused);
  EXPECT_EQ(a.accept(decoded(3 + 32767)).kind, FrameVerdict::Accepted);

  // A new session starts afresh: an id the last session had is fine there.
  EXPECT_EQ(a.accept(decoded(3, 0, 2)).kind, FrameVerdict::Accepted);
  EXPECT_TRUE(a.new_session());

  // A new worker: reset() forgets the ring and the sessions.
  a.reset();
  EXPECT_EQ(a.accept(decoded(3)).kind, FrameVerdict::ProtocolError);
}

TEST(FrameAcceptor, FrameIdAheadRule) {
  EXPECT_TRUE(frame_id_ahead(1, 2));
  EXPECT_TRUE(frame_id_ahead(65535, 1));
  EXPECT_TRUE(frame_id_ahead(65000, 100));
  EXPECT_FALSE(frame_id_ahead(100, 65000));
  EXPECT_FALSE(frame_id_ahead(5, 5));
  EXPECT_TRUE(frame_id_ahead(1, 32767));
  EXPECT_FALSE(frame_id_ahead(1, 32768 + 1));
  // 64-bit ids (USB3 Vision, GigE Vision 2 extended ids): strictly increasing.
  EXPECT_TRUE(frame_id_ahead(70000, 70001));
  EXPECT_FALSE(frame_id_ahead(70001, 70000));
}

TEST(WorkerMessages, ARepliedValueMustAnswerWhatWasAsked) {
  const std::vector<std::string> asked = {"ExposureTime", "Width"};
  EXPECT_EQ(reply_mismatch(asked, {{"ExposureTime", 5000.0}, {"Width", std::int64_t(64)}}), "");
  EXPECT_EQ(reply_mismatch(asked, {{"ExposureTime", 5000.0}}), "1 values for 2 names");
  EXPECT_EQ(reply_mismatch(asked, {{"Width", std::int64_t(64)}, {"ExposureTime", 5000.0}}),
            "value 0 is named 'Width', asked 'ExposureTime'");
  EXPECT_EQ(reply_mismatch(asked, {{"ExposureTime", std::string("5000")}, {"Width", std::int64_t(64)}}),
            "ExposureTime is not of type " + std::string(feature_type_name(FeatureType::Float)));
  EXPECT_EQ(reply_mismatch({"NoSuch"}, {{"NoSuch", 1.0}}), "'NoSuch' is not an allow-listed feature");
}

TEST(WorkerMessages, RoundTrips) {
  CameraStatus st;
  st.state = CameraState::Streaming;
  st.counters.frames_good = 12;
  st.counters.losses = 2;
  st.session = 3;
  st.last_error = "x";
  CameraInfo info;
  info.device_id = "d";
  info.serial = "S1";
  info.sensor_width = 2448;
  info.packet_size = 1500;
  st.info = info;
  FrameGeometry g;
  g.width = 64;
  g.height = 32;
  g.format = *find_pixel_format("Mono8");
  st.geometry = g;
  st.temperature_c = 41.5;
  st.ptp = PtpReading{true, "Slave", -2500, true, 37'000'000'000};
  Result<WorkerMessage> r = decode_worker_message(bytes_of(encode_status(st)));
  ASSERT_TRUE(r) << r.message();
  const CameraStatus &back = std::get<WorkerStatus>(*r).status;
  EXPECT_EQ(back.state, CameraState::Streaming);
  EXPECT_EQ(back.counters.frames_good, 12u);
  EXPECT_EQ(back.counters.losses, 2u);
  EXPECT_EQ(back.session, 3u);
  ASSERT_TRUE(back.info);
  EXPECT_EQ(back.info->serial, "S1");
  EXPECT_EQ(back.info->packet_size, 1500u);
  ASSERT_TRUE(back.geometry);
  EXPECT_EQ(back.geometry->width, 64);
  EXPECT_EQ(*back.temperature_c, 41.5);
  EXPECT_EQ(back.ptp, st.ptp) << "the worker's PTP reading reaches polard";
  EXPECT_TRUE(back.ptp->slave());

  r = decode_worker_message(bytes_of(encode_reply(9, NamedFeatureValues{{"Gain", 2.5}, {"Width", std::int64_t(64)}})));
  ASSERT_TRUE(r) << r.message();
  const auto &reply = std::get<WorkerReply>(*r);
  EXPECT_EQ(reply.id, 9u);
  ASSERT_FALSE(is_error(reply.result));
  EXPECT_EQ(std::get<double>(value_of(reply.result)[0].second), 2.5);
  EXPECT_EQ(std::get<std::int64_t>(value_of(reply.result)[1].second), 64);

  r = decode_worker_message(bytes_of(encode_reply(4, FeatureError{FeatureErrorCode::ReadOnly, "T", "read-only"})));
  ASSERT_TRUE(r) << r.message();
  ASSERT_TRUE(is_error(std::get<WorkerReply>(*r).result));
  EXPECT_EQ(error_of(std::get<WorkerReply>(*r).result).code, FeatureErrorCode::ReadOnly);

  CameraConfig c;
  c.serial = "S9";
  c.width = 320;
  c.exposure_us = 5000;
  c.buffers = 6;
  c.reverse_x.reset(); // `leave`
  c.reverse_y = true;
  c.trigger = {.mode = TriggerMode::Hardware, .line = "Line2", .activation = "FallingEdge", .delay_us = 1500, .delay_given = true};
  c.ptp = {.enable = false, .tai = false};
  SupervisorOptions o;
  o.queue_capacity = 3;
  Result<ParentMessage> p = decode_parent_message(bytes_of(encode_start(c, o, 4)));
  ASSERT_TRUE(p) << p.message();
  const auto &start = std::get<WorkerStartOptions>(*p);
  EXPECT_EQ(start.camera.serial, "S9");
  EXPECT_EQ(start.camera.width, 320);
  EXPECT_FALSE(start.camera.height.has_value()) << "an unset key stays unset";
  EXPECT_EQ(start.camera.exposure_us, 5000.0);
  EXPECT_FALSE(start.camera.reverse_x.has_value()) << "leave is not the default false";
  EXPECT_EQ(start.camera.reverse_y, true);
  EXPECT_EQ(start.camera.trigger, c.trigger) << "the worker triggers as the config says";
  EXPECT_EQ(start.camera.ptp, c.ptp);
  EXPECT_EQ(start.options.queue_capacity, 3);
  EXPECT_EQ(start.ring_slots, 4);
}

} // namespace
} // namespace polar::camera
