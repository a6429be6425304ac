#pragma once
// Command line of polar-fake-camera (contract: docs/architecture.md, plus fault
// injection and tuning options).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "scene/lcd_settings.h"

namespace polar::fake_camera {

struct FakeCameraOptions {
  std::string serial;
  std::string interface_name = "lo";
  std::string scene = "spheres";
  std::uint64_t seed = 0;
  double fps = 10.0;
  int width = 2448;
  int height = 2048;
  int offset_x = 0;
  int offset_y = 0;
  std::string pixel_format = "Mono8";
  double lost_ratio = 0.0;
  bool noise = false;
  // Fault injection: after `stall_after` frames, send nothing for `stall_seconds`.
  std::optional<std::uint64_t> stall_after;
  double stall_seconds = 5.0;
  // Fault injection: after `frame_id_jump_after` frames, skip `frame_id_jump_size` ids once.
  std::optional<std::uint64_t> frame_id_jump_after;
  std::uint32_t frame_id_jump_size = 1000;
  // Leave the stream source port register (SCSP0) at 0, as cameras that do not implement it
  // do: receivers cannot pin their stream socket to the camera.
  bool hide_stream_source_port = false;
  // --scene lcd: the screen directory (screen.txt in, shown.txt out; README) and how the
  // screen emits (--lcd-alpha-deg, --lcd-gamma, --lcd-black, --lcd-gain, --lcd-ambient).
  std::string lcd_screen_dir;
  scene::LcdSettings lcd;
  // Sensor imperfections for any scene (scene/render.h): --polariser-offsets-deg a,b,c,d
  // and --crosstalk C.
  std::array<float, 4> polariser_offsets_deg{0.0f, 0.0f, 0.0f, 0.0f};
  float crosstalk = 0.0f;
  int render_threads = 0; // 0: automatic
  int prerender = 0;      // N > 0: serve N renders in a loop (frame index i shows scene frame i mod N)
  double stats_interval_s = 0.0; // 0: no periodic statistics line
  // The device clock (the frames' timestamps). Unset: Aravis' fake camera's, the host's
  // CLOCK_REALTIME. Set: a clock that starts at clock_offset_s when the camera starts and runs
  // (1 + clock_drift_ppm / 1e6) times as fast as CLOCK_REALTIME (camera/device_clock_mapper.h
  // is tested against it).
  std::optional<double> clock_drift_ppm, clock_offset_s;
  // Hardware trigger simulation (trigger_line.h): SIGUSR1 is a rising and SIGUSR2 a falling
  // edge on this line, 0..3 for Line0..Line3.
  int trigger_line = 0;
  // PTP simulation (ptp_clock.h), once a client sets PtpEnable: Slave after ptp_lock_s, then
  // a clock of host CLOCK_REALTIME + ptp_offset_ns + uniform(-ptp_jitter_ns, ptp_jitter_ns)
  // per frame; with ptp_master the camera is the master (Master, CLOCK_REALTIME). With
  // ptp_fault_after_s, Faulty that long after reaching Slave (the clock free-runs again).
  double ptp_lock_s = 2.0;
  std::int64_t ptp_offset_ns = 0;
  std::int64_t ptp_jitter_ns = 0;
  bool ptp_master = false;
  std::optional<double> ptp_fault_after_s;
  // --replay FILE: serve a polard recording's frames instead of the scene (recording_replay.h),
  // in a loop or, with --replay-once, once; at the recorded rate unless --fps is given.
  std::string replay_path;
  bool replay_once = false;
  bool replay_rate_recorded = false; // --replay-rate recorded: the recorded rate or an error
  // Which window, format and rate options were given: a replay takes them from the recording
  // and refuses given ones that disagree.
  bool window_given = false, offset_given = false, pixel_format_given = false, fps_given = false;
  bool help = false;
};

// Parses argv (without the program name). Errors name the option, the bad value and what
// is accepted.
Result<FakeCameraOptions> parse_fake_camera_options(const std::vector<std::string> &args);

std::string fake_camera_usage();

} // namespace polar::fake_camera
