#pragma once
// One Aravis ArvGvFakeCamera serving our IMX250MZR-like GenICam description, whose fill
// callback renders the synthetic scene (through FrameRenderer), or serves a recording's
// frames (--replay, through RecordingReplay), and injects the faults the options ask for
// (packet loss, a stall, a frame-id jump).
//
// Threads: ArvGvFakeCamera runs one thread that answers GVCP, paces frames and calls the
// fill callback; the fault state and the loss ratio property are touched from that thread
// only, after start-up. The trigger thread (trigger_scheduler.h) shares registers with it:
// the trigger, acquisition, exposure and PTP words, each a 32-bit aligned word read and
// written whole (the handshake on 0x30c is argued there), and the PtpClock (a mutex).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "capture_settings.h"
#include "core/status.h"
#include "fake_camera_options.h"
#include "frame_renderer.h"
#include "ptp_clock.h"
#include "recording_replay.h"
#include "scene/lcd_screen_link.h"
#include "scene/scene.h"
#include "trigger_scheduler.h"

typedef struct _ArvGvFakeCamera ArvGvFakeCamera;
typedef struct _ArvFakeCamera ArvFakeCamera;
typedef struct _ArvBuffer ArvBuffer;

namespace polar::fake_camera {

struct FakeCameraStats {
  std::uint64_t frames_produced = 0; // fill callbacks (frame indices used up)
  std::uint64_t frames_sent = 0;     // of those, not suppressed by a stall (packet loss aside)
  std::uint64_t frames_failed = 0;   // settings the renderer refused (zero image sent)
  std::uint64_t last_index = 0;
  double last_render_ms = 0.0;
  int prerendered = 0; // --prerender: frames kept for the current settings
  bool replay_ended = false; // --replay-once: the last recorded frame was sent
  std::uint64_t replay_waits = 0; // --replay: frames the camera thread waited for (RecordingReplay::waits)
  std::uint64_t triggers_accepted = 0;   // triggers that started a frame (trigger_scheduler.h)
  std::uint64_t triggers_rejected = 0;   // wrong TriggerMode/TriggerSource/TriggerActivation, or not acquiring
  std::uint64_t triggers_overlapped = 0; // came while the previous triggered frame was not sent yet
};

// Error unless `name` is the name or IPv4 address of an interface here (ArvGvFakeCamera
// itself only logs that at debug level); the message lists the interfaces present.
Status check_interface(const std::string &name);

class FakeCamera {
public:
  // Starts serving. `genicam_xml` is the description clients download. Errors: the GVCP
  // port could not be bound (another camera serves that address), the XML was refused.
  // With `replay` (--replay), the frames are the recording's; `options` must have been
  // fitted to it (fit_options_to_replay). With `screen` (--scene lcd; `scene` is its
  // LcdScene), the camera thread looks at the screen file before each frame and
  // acknowledges what was sent (scene/lcd_screen_link.h).
  static Result<std::unique_ptr<FakeCamera>> start(const FakeCameraOptions &options, const scene::Scene &scene,
                                                   const std::string &genicam_xml,
                                                   std::unique_ptr<RecordingReplay> replay = nullptr,
                                                   std::optional<scene::LcdScreenLink> screen = std::nullopt);
  ~FakeCamera(); // stops serving; returns within a frame render
  FakeCamera(const FakeCamera &) = delete;
  FakeCamera &operator=(const FakeCamera &) = delete;

  std::string device_id() const { return "Aravis-Fake-" + options_.serial; }
  std::string address() const; // IPv4 address of the served interface
  FakeCameraStats stats() const;
  // With --clock-drift-ppm or --clock-offset-s: how the frames' timestamps relate to host time
  // ("device clock: T0 ns at host CLOCK_REALTIME H0 ns, D ppm fast"); with a --ptp-* option
  // a second line says what PtpEnable does ("PTP: ..."); empty without either. The trigger
  // thread prints "PTP status S at host CLOCK_REALTIME H ns" at each PtpStatus change, and
  // when the clock free-runs again "; device clock: ..." with its new relation.
  std::string describe_clock() const;

private:
  FakeCamera(const FakeCameraOptions &options, const scene::Scene &scene, std::unique_ptr<RecordingReplay> replay,
             std::optional<scene::LcdScreenLink> screen);
  static void fill_pattern_callback(ArvBuffer *buffer, void *self, unsigned exposure_us, unsigned gain,
                                    unsigned pixel_format);
  void fill(ArvBuffer *buffer);
  // --replay: an error naming the register when a client changed the window or format.
  Status check_replay_settings(const CaptureSettings &settings) const;
  // --replay-once after the last frame: stop acquisition and say so (once).
  void end_replay();
  void initialise_registers();
  CaptureSettings read_settings() const;
  std::uint32_t read_register(std::uint32_t address) const;
  void write_register(std::uint32_t address, std::uint32_t value);
  void write_string(std::uint32_t address, std::uint32_t length, const std::string &text);
  void apply_lost_ratio(double ratio);
  std::uint64_t index_after(std::uint64_t produced, std::uint64_t next_index) const;

  const FakeCameraOptions options_;
  FrameRenderer renderer_;
  const std::unique_ptr<RecordingReplay> replay_; // null unless --replay
  std::optional<scene::LcdScreenLink> screen_;    // --scene lcd; camera thread only
  std::string last_screen_error_;
  int sensor_width_ = 0, sensor_height_ = 0;      // the scene's, or the recording's window + phase
  ArvGvFakeCamera *gv_camera_ = nullptr;
  ArvFakeCamera *camera_ = nullptr; // owned by gv_camera_

  // Camera-thread state.
  std::vector<std::uint8_t> frame_bytes_;
  std::uint64_t next_index_ = 0;
  bool jumped_ = false;
  bool stall_started_ = false;
  std::chrono::steady_clock::time_point stall_end_;
  double applied_lost_ratio_ = 0.0;
  double streaming_seconds_ = 0.0;
  std::chrono::steady_clock::time_point last_fill_;
  std::string last_error_;
  const std::int64_t clock_start_host_ns_; // CLOCK_REALTIME when the camera was made (its clock's start)
  PtpClock clock_;                         // the device clock
  std::unique_ptr<TriggerScheduler> triggers_;

  // Guards the loss-ratio property against the destructor (see ~FakeCamera).
  std::mutex property_mutex_;
  bool stopping_ = false;

  // Read by stats() from other threads.
  std::atomic<std::uint64_t> frames_produced_{0};
  std::atomic<std::uint64_t> frames_sent_{0};
  std::atomic<std::uint64_t> frames_failed_{0};
  std::atomic<std::uint64_t> last_index_{0};
  std::atomic<bool> replay_ended_{false};
};

} // namespace polar::fake_camera
