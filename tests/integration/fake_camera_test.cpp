// polar-fake-camera as the daemon sees it: the real binary, opened through Aravis over
// GigE Vision on loopback. Every received frame is compared with what the scene library
// renders for the frame index its frame id carries (tests/fake-camera/frame_index.h).
//
// Only one fake camera can serve 127.0.0.1 at a time (the GVCP port 3956 is bound without
// reuse), so a camera that finds the port taken (exit status 3) is restarted until the
// other one (another test process under `ctest -j`) is gone.
#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/mosaic_phase.h"
#include "fake_camera_process.h"
#include "core/pixel_format.h"
#include "scene/render.h"
#include "scene/scene.h"
#include "tests/fake-camera/capture_settings.h"
#include "tests/fake-camera/frame_index.h"

namespace polar::fake_camera {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using test::fake_camera_binary;
using test::FakeCameraProcess;
using test::GObjectUnref;
using test::take_error;

std::string unique_serial() {
  static int counter = 0;
  return "FT" + std::to_string(::getpid() % 100000) + "n" + std::to_string(counter++);
}

struct ReceivedFrame {
  ArvBufferStatus status = ARV_BUFFER_STATUS_UNKNOWN;
  std::uint64_t frame_id = 0;
  int x = 0, y = 0, width = 0, height = 0;
  std::uint32_t pixel_format = 0;
  std::vector<std::uint8_t> data;
  Clock::time_point received;
};

// One camera opened by serial, with one stream. Declared after the process it talks to,
// so that it is released while the camera still answers (tearing down a vanished GigE
// device blocks for seconds).
class CameraClient {
public:
  // Finds the device whose serial number matches (opening by bare serial fails).
  static std::optional<std::string> find_device_id(const std::string &serial, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    do {
      arv_update_device_list();
      for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
        const char *s = arv_get_device_serial_nbr(i);
        if (s && serial == s)
          return std::string(arv_get_device_id(i));
      }
      std::this_thread::sleep_for(100ms);
    } while (Clock::now() < deadline);
    return std::nullopt;
  }

  Status open(const std::string &serial) {
    const auto id = find_device_id(serial, 10s);
    if (!id)
      return Status::error("no Aravis device with serial " + serial + " was discovered");
    device_id_ = *id;
    GError *error = nullptr;
    // Another client that talks to 127.0.0.1 (a test whose own camera just vanished from
    // that address) can grab control of a fresh camera before we do; then retry.
    for (int attempt = 0; attempt < 5; ++attempt) {
      camera_.reset(arv_camera_new(id->c_str(), &error));
      if (!camera_)
        return Status::error("arv_camera_new(" + *id + "): " + take_error(error));
      if (arv_gv_device_is_controller(ARV_GV_DEVICE(arv_camera_get_device(camera_.get()))))
        return {};
      camera_.reset();
      std::this_thread::sleep_for(1s);
    }
    return Status::error("could not take control of " + *id + ": another client controls the camera at its address");
  }

  ~CameraClient() { close(); }

  void close() {
    if (stream_) {
      stop_stream();
    }
    camera_.reset();
  }

  ArvCamera *camera() { return camera_.get(); }
  const std::string &device_id() const { return device_id_; }

  Status set_integer(const char *feature, std::int64_t value) {
    GError *error = nullptr;
    arv_camera_set_integer(camera(), feature, value, &error);
    return error ? Status::error(std::string(feature) + ": " + take_error(error)) : Status();
  }
  Status set_float(const char *feature, double value) {
    GError *error = nullptr;
    arv_camera_set_float(camera(), feature, value, &error);
    return error ? Status::error(std::string(feature) + ": " + take_error(error)) : Status();
  }
  Status set_string(const char *feature, const char *value) {
    GError *error = nullptr;
    arv_camera_set_string(camera(), feature, value, &error);
    return error ? Status::error(std::string(feature) + ": " + take_error(error)) : Status();
  }
  Status set_boolean(const char *feature, bool value) {
    GError *error = nullptr;
    arv_camera_set_boolean(camera(), feature, value, &error);
    return error ? Status::error(std::string(feature) + ": " + take_error(error)) : Status();
  }
  std::int64_t get_integer(const char *feature) {
    GError *error = nullptr;
    const std::int64_t v = arv_camera_get_integer(camera(), feature, &error);
    EXPECT_EQ(error, nullptr) << feature << ": " << take_error(error);
    return v;
  }
  double get_float(const char *feature) {
    GError *error = nullptr;
    const double v = arv_camera_get_float(camera(), feature, &error);
    EXPECT_EQ(error, nullptr) << feature << ": " << take_error(error);
    return v;
  }
  std::string get_string(const char *feature) {
    GError *error = nullptr;
    const char *v = arv_camera_get_string(camera(), feature, &error);
    EXPECT_EQ(error, nullptr) << feature << ": " << take_error(error);
    return v ? v : "";
  }

  Status start_stream(int n_buffers = 8) {
    GError *error = nullptr;
    stream_.reset(arv_camera_create_stream(camera(), nullptr, nullptr, &error));
    if (!stream_)
      return Status::error("arv_camera_create_stream: " + take_error(error));
    // Frame-sized socket buffer (docs/architecture.md); the fake camera ignores
    // resend requests, so do not send any.
    g_object_set(stream_.get(), "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, "packet-resend",
                 ARV_GV_STREAM_PACKET_RESEND_NEVER, nullptr);
    const guint payload = arv_camera_get_payload(camera(), &error);
    if (error)
      return Status::error("PayloadSize: " + take_error(error));
    for (int i = 0; i < n_buffers; ++i)
      arv_stream_push_buffer(stream_.get(), arv_buffer_new(payload, nullptr));
    arv_camera_start_acquisition(camera(), &error);
    if (error)
      return Status::error("AcquisitionStart: " + take_error(error));
    return {};
  }

  void stop_stream() {
    if (!stream_)
      return;
    arv_camera_stop_acquisition(camera(), nullptr);
    arv_stream_set_emit_signals(stream_.get(), FALSE);
    stream_.reset();
  }

  // The next buffer the stream delivers (any status), or nullopt after `timeout`.
  std::optional<ReceivedFrame> pop(std::chrono::milliseconds timeout = 3s) {
    ArvBuffer *buffer = arv_stream_timeout_pop_buffer(stream_.get(), guint64(timeout.count()) * 1000);
    if (!buffer)
      return std::nullopt;
    ReceivedFrame f;
    f.received = Clock::now();
    f.status = arv_buffer_get_status(buffer);
    f.frame_id = arv_buffer_get_frame_id(buffer);
    if (f.status == ARV_BUFFER_STATUS_SUCCESS) {
      arv_buffer_get_image_region(buffer, &f.x, &f.y, &f.width, &f.height);
      f.pixel_format = arv_buffer_get_image_pixel_format(buffer);
      size_t size = 0;
      const auto *data = static_cast<const std::uint8_t *>(arv_buffer_get_image_data(buffer, &size));
      f.data.assign(data, data + size);
    }
    arv_stream_push_buffer(stream_.get(), buffer);
    return f;
  }

  // The next complete frame, skipping incomplete ones.
  std::optional<ReceivedFrame> pop_complete(std::chrono::milliseconds timeout = 5s) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      auto f = pop(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()));
      if (f && f->status == ARV_BUFFER_STATUS_SUCCESS)
        return f;
    }
    return std::nullopt;
  }

private:
  std::string device_id_;
  std::unique_ptr<ArvCamera, GObjectUnref> camera_;
  std::unique_ptr<ArvStream, GObjectUnref> stream_;
};

// ---- ground truth --------------------------------------------------------------------

std::vector<std::uint8_t> expected_bytes(const scene::Scene &scene, std::uint64_t index,
                                         const CaptureSettings &settings) {
  ImageF mosaic;
  const Status st = scene::render_frame(scene, index, settings.region, settings.exposure(), mosaic);
  EXPECT_TRUE(st.ok()) << st.message();
  const auto name = pixel_format_name(settings.pixel_format);
  EXPECT_TRUE(name.has_value());
  const auto format = find_pixel_format(name.value_or("Mono8"));
  std::vector<std::uint8_t> bytes;
  encode_mosaic(**format, mosaic, bytes);
  return bytes;
}

// Compares a received frame with the scene's render of the index its frame id carries.
::testing::AssertionResult frame_matches_scene(const ReceivedFrame &f, const scene::Scene &scene,
                                              const CaptureSettings &settings) {
  const auto index = first_index_for_frame_id(f.frame_id);
  if (!index)
    return ::testing::AssertionFailure() << "frame id " << f.frame_id << " is not one the camera produces";
  if (f.width != settings.region.width || f.height != settings.region.height || f.x != settings.region.offset_x ||
      f.y != settings.region.offset_y)
    return ::testing::AssertionFailure() << "frame region " << f.width << "x" << f.height << "+" << f.x << "+" << f.y
                                         << ", expected " << settings.region.describe();
  if (f.pixel_format != settings.pixel_format)
    return ::testing::AssertionFailure() << "pixel format 0x" << std::hex << f.pixel_format << ", expected 0x"
                                         << settings.pixel_format;
  const auto expected = expected_bytes(scene, *index, settings);
  if (f.data.size() != expected.size())
    return ::testing::AssertionFailure() << "frame of " << f.data.size() << " bytes, expected " << expected.size();
  for (std::size_t i = 0; i < expected.size(); ++i)
    if (f.data[i] != expected[i])
      return ::testing::AssertionFailure()
             << "frame id " << f.frame_id << " (index " << *index << ") differs from the scene at byte " << i
             << " (row " << i / (expected.size() / std::size_t(settings.region.height)) << "): got "
             << int(f.data[i]) << ", expected " << int(expected[i]);
  return ::testing::AssertionSuccess();
}

// ---- fixture -------------------------------------------------------------------------

class FakeCameraTest : public ::testing::Test {
protected:
  void SetUp() override {
    if (::access(fake_camera_binary().c_str(), X_OK) != 0)
      FAIL() << fake_camera_binary() << " is missing: build the polar-fake-camera target";
  }

  // Starts a camera with these extra options and opens it.
  void start_camera(std::vector<std::string> extra, const std::string &scene_name = "spheres",
                    std::uint64_t seed = 7) {
    serial_ = unique_serial();
    std::vector<std::string> args{"--serial", serial_, "--scene", scene_name, "--seed", std::to_string(seed)};
    args.insert(args.end(), extra.begin(), extra.end());
    process_ = std::make_unique<FakeCameraProcess>(args);
    ASSERT_TRUE(process_->start_and_wait_ready()) << "camera did not become ready:\n" << process_->output();
    auto scene = scene::make_scene({.name = scene_name, .seed = seed});
    ASSERT_TRUE(scene.ok()) << scene.message();
    scene_ = std::move(*scene);
    seed_ = seed;
    client_ = std::make_unique<CameraClient>();
    const Status st = client_->open(serial_);
    ASSERT_TRUE(st.ok()) << st.message() << "\ncamera output:\n" << process_->output();
  }

  // Sets the window and format through GenICam; returns what the camera should render.
  CaptureSettings configure(int width, int height, int offset_x, int offset_y, const char *pixel_format) {
    // Offsets first to 0 so that any window fits while it is being changed.
    for (Status st : {client_->set_integer("OffsetX", 0), client_->set_integer("OffsetY", 0),
                      client_->set_integer("Width", width), client_->set_integer("Height", height),
                      client_->set_integer("OffsetX", offset_x), client_->set_integer("OffsetY", offset_y),
                      client_->set_string("PixelFormat", pixel_format)})
      EXPECT_TRUE(st.ok()) << st.message();
    CaptureSettings s;
    s.region = scene::SensorRegion{offset_x, offset_y, width, height};
    s.pixel_format = pixel_format_code(pixel_format).value_or(0);
    s.noise_seed = seed_;
    return s;
  }

  void TearDown() override {
    client_.reset(); // while the camera still answers
    process_.reset();
  }

  std::string serial_;
  std::uint64_t seed_ = 0;
  std::unique_ptr<FakeCameraProcess> process_;
  std::unique_ptr<scene::Scene> scene_;
  std::unique_ptr<CameraClient> client_;
};

// ---- tests ---------------------------------------------------------------------------

TEST(FakeCameraFrameIndex, IdsStartAt65401AndWrapSkippingZero) {
  EXPECT_EQ(frame_id_for_index(0), 65401);
  EXPECT_EQ(frame_id_for_index(134), 65535);
  EXPECT_EQ(frame_id_for_index(135), 1);
  EXPECT_EQ(frame_id_for_index(135 + 65534), 65535);
  EXPECT_EQ(frame_id_for_index(135 + 65535), 1);
  for (std::uint64_t i : {0ull, 1ull, 134ull, 135ull, 136ull, 65534ull})
    EXPECT_EQ(first_index_for_frame_id(frame_id_for_index(i)), i);
  EXPECT_EQ(first_index_for_frame_id(0), std::nullopt);
  EXPECT_EQ(first_index_for_frame_id(65536), std::nullopt);

  FrameIndexUnwrapper unwrap;
  for (std::uint64_t i = 65000; i < 2 * 65535 + 500; i += 97)
    EXPECT_EQ(unwrap.index_for(frame_id_for_index(i)), i) << "index " << i;
}

TEST_F(FakeCameraTest, IsDiscoveredWithAnImx250mzrDescription) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--width", "640", "--height", "480"}));
  EXPECT_EQ(client_->device_id(), "Aravis-Fake-" + serial_);
  EXPECT_NE(process_->output().find("serving Aravis-Fake-" + serial_ + " on 127.0.0.1"), std::string::npos)
      << process_->output();
  EXPECT_EQ(client_->get_string("DeviceSerialNumber"), serial_);
  EXPECT_EQ(client_->get_string("DeviceVendorName"), "polard");
  EXPECT_EQ(client_->get_string("DeviceModelName"), "PolarFake IMX250MZR");
  EXPECT_EQ(client_->get_integer("SensorWidth"), 2448);
  EXPECT_EQ(client_->get_integer("SensorHeight"), 2048);
  EXPECT_EQ(client_->get_integer("Width"), 640);
  EXPECT_EQ(client_->get_integer("Height"), 480);
  EXPECT_EQ(client_->get_integer("WidthMax"), 2448);
  EXPECT_EQ(client_->get_string("PixelFormat"), "Mono8");
  EXPECT_EQ(client_->get_integer("PayloadSize"), 640 * 480);
  EXPECT_EQ(client_->get_string("PolarSceneName"), "spheres");
  EXPECT_EQ(client_->get_integer("PolarSceneSeed"), 7);
  EXPECT_NEAR(client_->get_float("AcquisitionFrameRate"), 10.0, 1e-3);
  const double temperature = client_->get_float("DeviceTemperature");
  EXPECT_GE(temperature, 20.0);
  EXPECT_LE(temperature, 60.0);

  guint n = 0;
  GError *error = nullptr;
  const char **names = arv_camera_dup_available_enumerations_as_strings(client_->camera(), "PixelFormat", &n, &error);
  ASSERT_NE(names, nullptr) << take_error(error);
  std::vector<std::string> formats(names, names + n);
  g_free(names);
  for (const char *want : {"Mono8", "Mono12p", "Mono16", "PolarizeMono8", "PolarizeMono12p", "PolarizeMono16"})
    EXPECT_NE(std::find(formats.begin(), formats.end(), want), formats.end()) << want;

  // Settings round-trip through the converters.
  ASSERT_TRUE(client_->set_float("ExposureTime", 2500.0).ok());
  EXPECT_NEAR(client_->get_float("ExposureTime"), 2500.0, 0.5);
  ASSERT_TRUE(client_->set_float("Gain", 3.25).ok());
  EXPECT_NEAR(client_->get_float("Gain"), 3.25, 0.005);
  ASSERT_TRUE(client_->set_float("AcquisitionFrameRate", 25.0).ok());
  EXPECT_NEAR(client_->get_float("AcquisitionFrameRate"), 25.0, 0.01);
  ASSERT_TRUE(client_->set_integer("OffsetX", 101).ok());
  EXPECT_EQ(client_->get_integer("WidthMax"), (2448 - 101) / 4 * 4);
}

TEST_F(FakeCameraTest, Mono8FramesEqualTheSceneForTheirFrameIndex) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "256", "--height", "128"}));
  const CaptureSettings s = configure(256, 96, 40, 20, "Mono8");
  ASSERT_TRUE(client_->start_stream().ok());
  std::optional<std::uint64_t> previous;
  for (int i = 0; i < 4; ++i) {
    const auto f = client_->pop_complete();
    ASSERT_TRUE(f) << "no complete frame\n" << process_->output();
    EXPECT_EQ(f->data.size(), std::size_t(256 * 96));
    EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
    const auto index = first_index_for_frame_id(f->frame_id);
    if (previous) {
      EXPECT_GT(*index, *previous);
    }
    previous = index;
  }
  // The camera's own record of the last index is at least the last one received.
  EXPECT_GE(std::uint64_t(client_->get_integer("PolarFrameIndex")), *previous);
}

TEST_F(FakeCameraTest, Mono12pFramesEqualTheSceneForTheirFrameIndex) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "256", "--height", "128"}, "texture", 11));
  const CaptureSettings s = configure(200, 64, 8, 30, "Mono12p");
  EXPECT_EQ(client_->get_integer("PayloadSize"), 200 * 64 * 3 / 2);
  ASSERT_TRUE(client_->start_stream().ok());
  for (int i = 0; i < 3; ++i) {
    const auto f = client_->pop_complete();
    ASSERT_TRUE(f) << "no complete frame\n" << process_->output();
    EXPECT_EQ(f->data.size(), std::size_t(200 * 64 * 3 / 2));
    EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
  }
}

TEST_F(FakeCameraTest, PolarizedFormatsCarryTheVendorCodeAndTheSceneWithExposureAndGain) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "128", "--height", "64", "--noise"}, "ramp", 3));
  CaptureSettings s = configure(128, 64, 0, 0, "PolarizeMono12p");
  ASSERT_TRUE(client_->set_float("ExposureTime", 6000.0).ok());
  ASSERT_TRUE(client_->set_float("Gain", 2.5).ok());
  s.exposure_us = 6000;
  s.gain_centi_db = 250;
  s.noise = true;
  ASSERT_TRUE(client_->start_stream().ok());
  auto f = client_->pop_complete();
  ASSERT_TRUE(f) << process_->output();
  EXPECT_EQ(f->pixel_format, 0x810C0047u);
  EXPECT_EQ(f->data.size(), std::size_t(128 * 64 * 3 / 2));
  EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
  client_->stop_stream();

  s = configure(128, 64, 0, 0, "PolarizeMono16");
  s.exposure_us = 6000;
  s.gain_centi_db = 250;
  s.noise = true;
  ASSERT_TRUE(client_->start_stream().ok());
  f = client_->pop_complete();
  ASSERT_TRUE(f) << process_->output();
  EXPECT_EQ(f->pixel_format, 0x81100007u);
  EXPECT_EQ(f->data.size(), std::size_t(128 * 64 * 2));
  EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
}

// The phase check does not trust the renderer's own phase logic: the received mosaic is
// compared with the truth planes seen through filters in an explicitly given phase.
TEST_F(FakeCameraTest, OddOffsetXShiftsTheMosaicPhase) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "128", "--height", "64"}, "ramp", 5));
  // Near the bottom, where the ramp scene is strongly polarized (DoLP about 0.85).
  const CaptureSettings s = configure(128, 64, 101, 1900, "Mono16");
  ASSERT_TRUE(client_->start_stream().ok());
  const auto f = client_->pop_complete();
  ASSERT_TRUE(f) << process_->output();
  EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));

  ImageF received;
  ASSERT_TRUE(decode_mosaic(**find_pixel_format("Mono16"), f->data, f->width, f->height, received).ok());
  scene::Truth truth;
  ASSERT_TRUE(scene::render_truth(*scene_, *first_index_for_frame_id(f->frame_id), s.region, truth).ok());
  auto max_error = [&](MosaicPhase phase) {
    ImageF expected;
    EXPECT_TRUE(scene::render_mosaic(truth, phase, s.exposure(), expected).ok());
    float worst = 0.0f;
    for (std::size_t i = 0; i < expected.size(); ++i)
      worst = std::max(worst, std::abs(expected.data()[i] - received.data()[i]));
    return worst;
  };
  // OffsetX 101 is odd, OffsetY 1900 even: delivered pixel (0,0) sits under the sensor's 45
  // degree filter.
  EXPECT_EQ((MosaicPhase{1, 0}.filter_at(0, 0)), FilterAngle::Deg45);
  EXPECT_LT(max_error(MosaicPhase{1, 0}), 1e-4f);
  EXPECT_GT(max_error(MosaicPhase{0, 0}), 0.05f);
}

TEST_F(FakeCameraTest, ReverseXMirrorsTheWindow) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "128", "--height", "64"}, "spheres", 9));
  CaptureSettings s = configure(160, 48, 301, 500, "Mono8");
  ASSERT_TRUE(client_->set_boolean("ReverseX", true).ok());
  s.region.reverse_x = true;
  ASSERT_TRUE(client_->start_stream().ok());
  const auto f = client_->pop_complete();
  ASSERT_TRUE(f) << process_->output();
  EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
}

TEST_F(FakeCameraTest, FullSensorMono8FrameArrivesIntact) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "5"}));
  const CaptureSettings s = configure(2448, 2048, 0, 0, "Mono8");
  ASSERT_TRUE(client_->set_integer("GevSCPSPacketSize", 9000).ok());
  ASSERT_TRUE(client_->start_stream(4).ok());
  const auto f = client_->pop_complete(10s);
  ASSERT_TRUE(f) << process_->output();
  EXPECT_EQ(f->data.size(), std::size_t(2448 * 2048));
  EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
}

TEST_F(FakeCameraTest, PacketLossBreaksFramesButNeverCorruptsCompleteOnes) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "40", "--width", "256", "--height", "128", "--lost-ratio", "0.1"}));
  const CaptureSettings s = configure(256, 128, 0, 0, "Mono8");
  // 4 data packets per frame plus leader and trailer: about half the frames lose one.
  ASSERT_TRUE(client_->set_integer("GevSCPSPacketSize", 9000).ok());
  ASSERT_TRUE(client_->start_stream().ok());
  int complete = 0, broken = 0;
  const auto deadline = Clock::now() + 4s;
  while (Clock::now() < deadline && (complete < 2 || broken < 2)) {
    const auto f = client_->pop(1s);
    if (!f)
      continue;
    if (f->status == ARV_BUFFER_STATUS_SUCCESS) {
      ++complete;
      EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
    } else {
      ++broken;
    }
  }
  EXPECT_GE(broken, 2) << "a 10% packet loss broke no frame";
  EXPECT_GE(complete, 1);
}

TEST_F(FakeCameraTest, StallStopsFramesForTheGivenTime) {
  ASSERT_NO_FATAL_FAILURE(start_camera(
      {"--fps", "20", "--width", "128", "--height", "64", "--stall-after", "5", "--stall-seconds", "1.5"}));
  const CaptureSettings s = configure(128, 64, 0, 0, "Mono8");
  ASSERT_TRUE(client_->start_stream().ok());
  std::optional<ReceivedFrame> previous;
  double longest_gap_s = 0.0;
  std::uint64_t index_step_at_gap = 0;
  const auto deadline = Clock::now() + 6s;
  while (Clock::now() < deadline) {
    auto f = client_->pop_complete(3s);
    ASSERT_TRUE(f) << "no frame after the stall\n" << process_->output();
    if (previous) {
      const double gap = std::chrono::duration<double>(f->received - previous->received).count();
      if (gap > longest_gap_s) {
        longest_gap_s = gap;
        index_step_at_gap = *first_index_for_frame_id(f->frame_id) - *first_index_for_frame_id(previous->frame_id);
      }
    }
    if (longest_gap_s > 1.0 && previous) {
      EXPECT_TRUE(frame_matches_scene(*f, *scene_, s)); // frames after the stall are good
      break;
    }
    previous = std::move(f);
  }
  EXPECT_GE(longest_gap_s, 1.2);
  EXPECT_LE(longest_gap_s, 3.0);
  // The stalled frames used up their indices (about 1.5 s * 20 fps).
  EXPECT_GE(index_step_at_gap, 20u);
}

TEST_F(FakeCameraTest, FrameIdJumpSkipsIdsOnceAndFramesStayConsistent) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "128", "--height", "64", "--frame-id-jump", "4",
                                        "--frame-id-jump-size", "500"}));
  const CaptureSettings s = configure(128, 64, 0, 0, "Mono8");
  ASSERT_TRUE(client_->start_stream().ok());
  std::vector<std::uint64_t> indices;
  while (indices.size() < 10) {
    const auto f = client_->pop_complete();
    ASSERT_TRUE(f) << process_->output();
    EXPECT_TRUE(frame_matches_scene(*f, *scene_, s));
    indices.push_back(*first_index_for_frame_id(f->frame_id));
  }
  int jumps = 0;
  for (std::size_t i = 1; i < indices.size(); ++i) {
    const std::uint64_t step = indices[i] - indices[i - 1];
    if (step > 100) {
      ++jumps;
      EXPECT_GE(step, 501u);
      EXPECT_LE(step, 510u);
    }
  }
  EXPECT_EQ(jumps, 1);
}

TEST_F(FakeCameraTest, SigtermWhileStreamingExitsCleanlyWithinOneSecond) {
  ASSERT_NO_FATAL_FAILURE(start_camera({"--fps", "30", "--width", "512", "--height", "256"}));
  configure(512, 256, 0, 0, "Mono12p");
  ASSERT_TRUE(client_->start_stream().ok());
  ASSERT_TRUE(client_->pop_complete()) << process_->output();
  const auto start = Clock::now();
  const auto code = process_->stop(SIGTERM, 3s);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_TRUE(code.has_value()) << "still running 3 s after SIGTERM";
  EXPECT_EQ(*code, 0) << process_->output();
  EXPECT_LT(seconds, 1.0);
  EXPECT_NE(process_->output().find("stopped after"), std::string::npos) << process_->output();
  // Releasing an Aravis device that vanished takes ~10 s of GVCP retries; a camera back
  // at the same address answers them at once (and Aravis keeps working with it).
  ASSERT_TRUE(process_->start_and_wait_ready()) << process_->output();
}

TEST(FakeCameraOptions, BadOptionsExitWithStatus2NamingTheOptionAndTheAcceptedValues) {
  if (::access(fake_camera_binary().c_str(), X_OK) != 0)
    FAIL() << fake_camera_binary() << " is missing: build the polar-fake-camera target";
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> mentions;
  };
  const std::vector<Case> cases = {
      {{"--serial", "X1", "--pixel-format", "BayerRG8"}, {"--pixel-format", "BayerRG8", "Mono12p", "PolarizeMono8"}},
      {{"--serial", "X1", "--scene", "moon"}, {"--scene", "moon", "spheres"}},
      {{"--serial", "X1", "--fps", "0"}, {"--fps", "[1, 1000]"}},
      {{"--serial", "X1", "--width", "1001", "--height", "100"}, {"--width", "multiple of 4"}},
      {{"--serial", "X1", "--lost-ratio", "1.5"}, {"--lost-ratio", "[0, 1]"}},
      {{"--serial", "X1", "--frobnicate"}, {"--frobnicate", "--serial"}},
      {{"--scene", "ramp"}, {"--serial", "required"}},
      {{"--serial", "much-too-long-serial-number"}, {"--serial", "15 characters"}},
      {{"--serial", "X1", "--interface", "nosuchif0"}, {"--interface", "nosuchif0", "lo"}},
  };
  for (const auto &c : cases) {
    FakeCameraProcess p(c.args);
    const auto code = p.run_to_exit();
    ASSERT_TRUE(code.has_value());
    const std::string out = p.output();
    EXPECT_EQ(*code, 2) << out;
    for (const auto &m : c.mentions)
      EXPECT_NE(out.find(m), std::string::npos) << "'" << m << "' not in: " << out;
  }

  FakeCameraProcess help({"--help"});
  EXPECT_EQ(help.run_to_exit(), 0);
  EXPECT_NE(help.output().find("--lost-ratio"), std::string::npos);
}

} // namespace
} // namespace polar::fake_camera
