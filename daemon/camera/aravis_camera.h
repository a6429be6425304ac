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
// code except the control-lost handler, which only sets an atomic flag, and they never
// finalise the device (ControlLostWatch). Frames are taken from the stream's output
// queue by next_buffer() on the owning thread, never processed on the stream thread.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera_features.h"
#include "camera/ptp_settings.h"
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

// Giving GigE Vision control back when the process dies of a fatal signal (the camera
// worker's handler, camera_worker.cpp). A camera keeps a dead controller's control channel
// until its heartbeat timeout (GevHeartbeatTimeout, 3 s by default), and refuses the next
// controller until then. Once enabled, every open GigE Vision camera keeps a duplicate of
// Aravis' GVCP socket (a camera takes writes from its controller's address and port only)
// and the GVCP WRITEREG datagram that clears CCP (0x0a00) for that camera;
// send_control_release() sends it to the camera of the newest open session.
void enable_control_release_on_crash();
// Async-signal-safe (an atomic load and sendto()); a no-op when no camera is open.
void send_control_release() noexcept;

// Listens to a device's "control-lost" signal and holds a reference to the device, so
// that the device is finalised by the thread that destroys the watch, never by the thread
// that emits the signal.
//
// Why: while a handler runs, g_signal_emit() holds a reference to the instance (GLib 2.74
// gsignal.c, g_signal_emit_valist: g_object_ref before the handler, g_object_unref after
// it returns). Aravis emits control-lost from its own threads (0.8.26 arvgvdevice.c: the
// GigE heartbeat thread; arvuvdevice.c: libusb's event thread). Were our last reference
// dropped while such an emission runs, the emission's unref would finalise the device on
// that thread, and arv_gv_device_finalize() joins the heartbeat thread: from itself,
// g_thread_join fails with "Resource deadlock avoided" and GLib aborts.
//
// So: disconnect() removes the handler (a later emission takes no reference: the signal
// has no class handler, and without a handler GLib returns before the ref) and waits
// until an emission that had already picked the handler has let go of it (the closure's
// destroy notify: after the emission's g_object_ref, before its g_object_unref). The
// destructor then waits until the watch's toggle reference is the device's last (its
// notify comes from whichever unref was the last but one, the emission's included) and
// drops it, finalising the device on the calling thread.
//
// The destructor's precondition: every other owner on our side (ArvCamera, ArvStream)
// has released the device, or is about to on another thread; it waits for them.
class ControlLostWatch {
public:
  explicit ControlLostWatch(GObject *device);
  ~ControlLostWatch();
  ControlLostWatch(const ControlLostWatch &) = delete;
  ControlLostWatch &operator=(const ControlLostWatch &) = delete;

  // Set (on the emitting thread) when the device emitted control-lost.
  bool fired() const { return fired_.load(std::memory_order_acquire); }
  // Removes the handler and waits until no emission holds it; idempotent. Must precede
  // the release of the other references (the destructor calls it if not done).
  void disconnect();

private:
  static void on_control_lost(GObject *device, gpointer self);
  static void on_handler_released(gpointer self, GClosure *closure);
  static void on_toggle(gpointer self, GObject *device, gboolean is_last_ref);

  GObject *device_;
  unsigned long handler_ = 0;
  std::atomic<bool> fired_{false};
  std::mutex mutex_;
  std::condition_variable changed_;
  bool handler_released_ = false; // the handler's closure is gone (no emission holds it)
  bool last_reference_ = false;   // the toggle reference is the device's only one
};

struct ControlRelease; // aravis_camera.cpp: one camera's armed crash release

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
  bool control_lost() const { return watch_.fired(); }
  // The camera is gone: teardown skips the polite AcquisitionStop that would only time out.
  void mark_lost() { lost_ = true; }

  const CameraInfo &info() const { return info_; }
  const FrameGeometry &geometry() const { return geometry_; }
  std::uint64_t payload_bytes() const { return payload_; }
  double exposure_us() const { return exposure_us_; }
  double gain_db() const { return gain_db_; }
  double frame_rate() const { return frame_rate_; }
  std::optional<double> read_temperature_c();
  std::optional<PtpReading> read_ptp(); // camera/ptp_settings.h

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

  LogFn log_;
  bool lost_ = false;
  // Declared before the Aravis handles, so destroyed after them: it drops the device's
  // last reference, here, once the camera and the stream have let go of theirs.
  ControlLostWatch watch_;
  GObjectPtr<ArvCamera> camera_; // released in the destructor, after the stream
  GObjectPtr<ArvStream> stream_;
  std::unique_ptr<ControlRelease> release_; // when enabled and GigE Vision
  CameraInfo info_;
  FrameGeometry geometry_;
  std::int64_t pixel_format_code_ = 0; // PFNC code the buffers must carry
  std::uint64_t payload_ = 0;
  std::uint64_t last_buffer_frame_id_ = 0;
  double exposure_us_ = 0.0, gain_db_ = 0.0, frame_rate_ = 0.0;
};

} // namespace polar::camera
