#pragma once
// One open camera, through Aravis: found by serial number, configured from
// CameraConfig, streaming into a pool of Aravis buffers. This is the Aravis boundary:
// GErrors become Status/FeatureError here, and nothing above sees an Aravis type.
//
// Threads: Aravis is not thread-safe, so every method is called from one thread (the
// supervisor's). The destructor may run on another thread (the supervisor's teardown
// thread) once nothing else uses the object: tearing down a camera that vanished
// blocks for seconds (GVCP retries), and must not stall the thread that owns the
// next session. Aravis' own threads (GV stream receiver, heartbeat) never run our
// code except the control-lost handler, which only sets an atomic flag. Frames are
// taken from the stream's output queue by next_buffer() on the owning thread, never
// processed on the stream thread.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera_features.h"
#include "camera/camera_log.h"
#include "camera/gobject_ptr.h"
#include "camera/raw_frame.h"
#include "config/daemon_config.h"
#include "core/status.h"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;

namespace polar::camera {

struct CameraInfo {
  std::string device_id; // Aravis device id, e.g. "Aravis-Fake-<serial>"
  std::string vendor, model, serial, firmware_version;
  std::string protocol; // "GigEVision", "USB3Vision", ...
  std::string address;  // device address as Aravis reports it (IP for GigE)
  int sensor_width = 0, sensor_height = 0;
  bool has_temperature = false; // DeviceTemperature is implemented
  unsigned packet_size = 0;     // GigE Vision stream packet size in force (0 otherwise)
};

struct DiscoveredCamera {
  std::string device_id, serial, vendor, model, address, protocol;
};

// Refreshes Aravis' device list (blocks about a second: GigE discovery waits for late
// answers) and returns what it found.
std::vector<DiscoveredCamera> discover_cameras();

// What happened to one buffer taken from the stream.
enum class BufferOutcome {
  None,       // no buffer within the timeout
  Good,       // complete, geometry as expected: copied into the frame
  Incomplete, // missing packets
  Timeout,    // the frame did not complete in time
  Mismatch,   // complete but of another size/format than configured (not delivered)
  Other,      // aborted, wrong packet id, size mismatch, non-image payload, ...
};

struct StreamStatistics {
  std::uint64_t completed = 0, failures = 0, underruns = 0; // Aravis' own counts
};

class AravisCamera {
public:
  // Finds the camera whose DeviceSerialNumber is config.serial, opens it, makes sure we
  // hold control (GigE Vision), applies the config's features (errors name the config
  // key, the value and what the camera accepts) and reads back what is in force. Blocks
  // for a second or more (discovery). Errors put a stable summary first and varying
  // detail after "; " (the supervisor logs a repeated summary once).
  static Result<std::unique_ptr<AravisCamera>> open(const CameraConfig &config, const LogFn &log);
  ~AravisCamera();
  AravisCamera(const AravisCamera &) = delete;
  AravisCamera &operator=(const AravisCamera &) = delete;

  // Creates the stream with `buffers` buffers of the current payload size (GigE: socket
  // buffer AUTO) and starts acquisition.
  Status start_streaming(int buffers);
  // Stops acquisition and releases the stream (the camera must be reachable to be quick).
  void stop_streaming();
  bool streaming() const { return stream_ != nullptr; }

  // Takes one buffer from the stream's output queue (waiting up to `timeout`), returns
  // it to the stream at once; a good one is first copied into `frame` (data and
  // metadata except sequence/session).
  BufferOutcome next_buffer(RawFrame &frame, std::chrono::microseconds timeout);
  // The frame id of the last buffer next_buffer() took, whatever its outcome (0: none).
  std::uint64_t last_buffer_frame_id() const { return last_buffer_frame_id_; }
  StreamStatistics stream_statistics() const;

  // Set by Aravis' heartbeat thread when the GigE Vision control privilege is gone.
  bool control_lost() const { return control_lost_.load(std::memory_order_acquire); }
  // The camera is gone: teardown skips the polite AcquisitionStop that would only time out.
  void mark_lost() { lost_ = true; }

  const CameraInfo &info() const { return info_; }
  const FrameGeometry &geometry() const { return geometry_; }
  std::uint64_t payload_bytes() const { return payload_; }
  double exposure_us() const { return exposure_us_; }
  double gain_db() const { return gain_db_; }
  double frame_rate() const { return frame_rate_; }
  std::optional<double> read_temperature_c();

  // Run-time access to allow-listed features (see camera_features.h). set_feature()
  // validates against the camera's current bounds, writes, reads back and returns the
  // value in force; geometry features need acquisition stopped (the supervisor does that).
  FeatureResult<FeatureBounds> feature_bounds(const FeatureSpec &spec);
  FeatureResult<FeatureValue> get_feature(const FeatureSpec &spec);
  FeatureResult<FeatureValue> set_feature(const FeatureSpec &spec, const FeatureValue &value);

private:
  AravisCamera(GObjectPtr<ArvCamera> camera, LogFn log);
  Status apply_config(const CameraConfig &config);
  Status apply_region(const CameraConfig &config);
  Status apply_setting(const char *key, const FeatureSpec &spec, const FeatureValue &value);
  Status configure_packet_size(int packet_size);
  Status refresh_geometry();
  // GigE Vision: the UDP port the camera streams from (register SCSP0), if it says.
  std::optional<std::uint16_t> stream_source_port();
  void refresh_settings();
  void read_info();
  // The first of spec.camera_names the camera implements, or nullptr.
  const char *camera_name(const FeatureSpec &spec);
  static void on_control_lost(void *device, void *self);

  LogFn log_;
  // Declared before the Aravis handles: the heartbeat thread that sets it is joined when
  // the device is finalised, in ~AravisCamera, before this member goes away.
  std::atomic<bool> control_lost_{false};
  bool lost_ = false;
  GObjectPtr<ArvCamera> camera_; // released in the destructor, after the stream
  GObjectPtr<ArvStream> stream_;
  unsigned long control_lost_handler_ = 0;
  CameraInfo info_;
  FrameGeometry geometry_;
  std::int64_t pixel_format_code_ = 0; // PFNC code the buffers must carry
  std::uint64_t payload_ = 0;
  std::uint64_t last_buffer_frame_id_ = 0;
  double exposure_us_ = 0.0, gain_db_ = 0.0, frame_rate_ = 0.0;
};

} // namespace polar::camera
