#pragma once
// The per-camera configuration of polard: one GLib key-file per camera serial
// (/etc/polard/<serial>.conf). Every key is documented in config/polard.conf.example;
// unknown groups or keys and bad values are errors that name the key, the value and
// what is accepted.
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/status.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_settings.h"

namespace polar {

enum class DropPolicy { DropOldest, DropNewest };
// What the pipeline does when frames arrive faster than it demosaics them ([demosaic]
// overload; pipeline/frame_pipeline.h). Latest: latest-frame-wins, for live viewing: the
// pipeline takes the newest waiting frame and skips (and counts) the older ones, so a frame
// waits at most about one processing time. Queue: every frame that fits the bounded queue is
// processed in turn (recording-style use; a full queue drops by drop_policy), so under
// overload each frame waits for the frames queued before it.
enum class OverloadPolicy { Latest, Queue };
enum class PlaneDtype { F32, U16, U8 };

// The value of a [camera] setting that keeps the camera's own.
inline constexpr const char *kLeaveCameraSetting = "leave";

// [camera] trigger: how frames start (docs/timing.md). Free: the camera free-runs at its
// frame rate (TriggerMode Off). Software: one frame per TriggerSoftware, which polard sends
// for a TriggerRequest (polarctl trigger). Hardware: one frame per edge on an input line.
// In both trigger modes a camera that sends nothing is waiting, not lost (lost_after_s is
// not applied; the GigE heartbeat still is).
enum class TriggerMode { Free, Software, Hardware };
const char *trigger_mode_name(TriggerMode mode); // "free", "software", "hardware"

struct TriggerConfig {
  TriggerMode mode = TriggerMode::Free;
  std::string line = "Line0";             // hardware: the TriggerSource, Line0 .. Line3
  std::string activation = "RisingEdge";  // hardware: TriggerActivation (a GenICam entry)
  double delay_us = 0.0;                  // software and hardware: TriggerDelay
  bool delay_given = false;               // trigger_delay_us was set (a camera without TriggerDelay is then an error)
  friend bool operator==(const TriggerConfig &, const TriggerConfig &) = default;
};

// [camera] ptp: IEEE 1588 on the camera (docs/timing.md, "PTP"). While the camera reports
// PtpStatus Slave, its timestamps are the PTP network's time, mapped to CLOCK_REALTIME by
// the timescale: TAI (PTP's own; host = device - the TAI-UTC offset) or UTC.
struct PtpConfig {
  std::optional<bool> enable;  // PtpEnable (GevIEEE1588) written at open; nullopt: leave the camera's
  bool tai = true;             // ptp_timescale = tai (default) or utc
  friend bool operator==(const PtpConfig &, const PtpConfig &) = default;
};

struct CameraConfig {
  std::string serial;                  // GenICam DeviceSerialNumber (required)
  // The settings written at every open of the camera; nullopt keeps the camera's own value
  // (no key, or the value `leave`).
  std::optional<std::string> pixel_format;
  std::optional<double> exposure_us;
  std::optional<double> gain_db;
  std::optional<double> frame_rate;
  std::optional<int> width, height, offset_x, offset_y;
  // The flips default to false, not to the camera's: a flip a client set would otherwise
  // outlive polard, mirroring every image without anyone asking for it.
  std::optional<bool> reverse_x = false, reverse_y = false;
  int packet_size = 0;                 // 0 = negotiate with the camera
  int buffers = 8;                     // Aravis stream buffer pool
  double lost_after_s = 3.0;           // no good frame for this long = camera lost (free-running only)
  double reconnect_max_backoff_s = 10.0;
  TriggerConfig trigger;
  PtpConfig ptp;
};

// The bounded queue between the camera and the pipeline (camera/frame_queue.h); its keys
// are in the [demosaic] group, queue_depth and drop_policy.
struct FrameQueueConfig {
  int depth = 4;
  DropPolicy drop_policy = DropPolicy::DropOldest;
  OverloadPolicy overload = OverloadPolicy::Latest;
};

// "latest" / "queue": the config values of [demosaic] overload.
const char *overload_policy_name(OverloadPolicy policy);

struct PublishConfig {
  std::vector<std::string> endpoints = {"tcp://127.0.0.1:5555"};
  std::vector<std::string> planes = {"intensity", "aolp", "dolp"};
  PlaneDtype dtype = PlaneDtype::F32;
  int send_hwm = 4;        // messages queued per subscriber before ZeroMQ drops
  int preview_downscale = 0; // 0 = no preview stream, else 2, 4 or 8
};

struct ControlConfig {
  std::string endpoint = "tcp://127.0.0.1:5556";
  int max_request_bytes = 65536;
};

// [security]: CURVE on both sockets (docs/security.md, README "Remote access").
// server_secret_key and authorized_keys are set together or not at all; the files are
// read and checked by the security layer (security/security_files.h), not here.
struct SecurityConfig {
  std::string server_secret_key; // a zcert .key_secret file; its public file drops "_secret"
  std::string authorized_keys;   // a file or a directory of files (security/authorized_keys.h)
  bool allow_insecure_remote = false; // serve a non-loopback endpoint without CURVE
  bool curve() const { return !server_secret_key.empty(); }
};

// [record]: polard's own recorder (StartRecordingRequest; pipeline/frame_recording.h). A
// request names a file only; it is created in `directory`, never anywhere else.
struct RecordConfig {
  std::string directory;            // absolute path; empty: recording requests are refused naming the key
  int queue_frames = 32;            // frames the writer thread may fall behind (each holds width*height*2 bytes)
  std::string compression = "none"; // as recording::Compression::parse accepts it
};

// [http]: the web view, /metrics and /healthz (daemon/web/, docs/web.md). Read-only.
// A non-loopback endpoint needs TLS (tls_certificate + tls_key) and a token (token_file),
// or [security] allow_insecure_remote = true: the same rule as for the ZeroMQ endpoints.
struct HttpConfig {
  std::string endpoint;          // "HOST:PORT" (PORT 0: ephemeral); empty: no HTTP server (the default)
  std::string tls_certificate;   // PEM certificate (chain) file; set with tls_key or not at all
  std::string tls_key;           // PEM private key; refused when readable or writable by others
  std::string token_file;        // a file holding the bearer token (one line, >= 32 characters)
  int max_viewers = 32;          // live streams open at once; the next one gets 503
  double view_fps = 10;          // pictures per second per viewer, at most (0.1 .. 60)
  int view_downscale = 0;        // view resolution: 1, 2, 4 or 8; 0: the smallest giving width <= 1280
  int jpeg_quality = 80;         // 10 .. 100
  int stall_timeout_s = 10;      // a viewer that takes no data for this long is disconnected (1 .. 300)
  bool enabled() const { return !endpoint.empty(); }
};

struct DaemonConfig {
  std::string source; // file it came from, for messages
  CameraConfig camera;
  DemosaicSettings demosaic;
  FrameQueueConfig queue;
  PublishConfig publish;
  ControlConfig control;
  SecurityConfig security;
  RecordConfig record;
  HttpConfig http;
  ConfidenceSettings confidence; // [confidence]
  std::string log_level = "info";
  // Whether [publish] planes asks for the validity or the aolp_sigma plane.
  bool wants_plane(std::string_view name) const;
};

// Parses key-file text; `source` names it in error messages. Besides the keys' values, the
// text itself is checked: no NUL bytes, each group and each key at most once (GLib alone
// would merge the groups and keep a key's last value). Numbers are decimal only.
Result<DaemonConfig> parse_daemon_config(const std::string &text, const std::string &source);
// The text of a config file: a regular file only (a directory, FIFO or device is refused;
// it is opened non-blocking, so a FIFO cannot hang the caller), at most 1 MiB; a file
// that cannot be opened or read says why (strerror).
Result<std::string> read_config_file(const std::string &path);
// read_config_file() then parse_daemon_config().
Result<DaemonConfig> load_daemon_config(const std::string &path);
// What a camera serial may be, in [camera] serial and in --serial alike (it names the config
// file, the systemd instance and the topic prefix "<serial>/polar"): 1-64 characters of
// ASCII letters, digits, '-', '_' or '.', not starting with '.'. GenICam's
// DeviceSerialNumber is a string of printable ASCII; real serials are digits and letters.
bool valid_serial(const std::string &serial);
// /etc/polard/<serial>.conf, or <dir>/<serial>.conf; the serial is validated (no path tricks).
Result<std::string> config_path_for_serial(const std::string &serial, const std::string &dir = "/etc/polard");

struct ConfigEntry {
  std::string section, key, value;
  friend bool operator==(const ConfigEntry &, const ConfigEntry &) = default;
};
// Every effective key (defaults included), sorted by section then key; unset optional
// camera settings are left out. Used for status and to tell what a reload changes.
std::vector<ConfigEntry> config_entries(const DaemonConfig &config);

// Whether a ZeroMQ endpoint can be reached only from this machine: ipc:// and inproc://,
// and tcp:// whose host is a numeric IPv4 address in 127.0.0.0/8 (read as ZeroMQ reads it:
// "127.1" too), ::1 (also "[::1]"), "localhost" or "lo" (the loopback interface). '*',
// 0.0.0.0, any other interface name or address is non-loopback, and so is anything else.
bool endpoint_is_loopback(std::string_view endpoint);
// Whether an [http] endpoint ("HOST:PORT") is reachable only from this machine: the hosts
// endpoint_is_loopback() accepts ("127.0.0.1", "127.1", "localhost", "::1", "[::1]"), not "lo".
bool http_endpoint_is_loopback(std::string_view endpoint);
// Whether [http] serves TLS with a token (what a non-loopback HTTP endpoint needs).
bool http_secured(const HttpConfig &http);
// The first endpoint of [publish], then [control], then [http] that is not loopback: its
// group ("publish", "control" or "http") and the endpoint.
std::optional<std::pair<std::string, std::string>> first_remote_endpoint(const DaemonConfig &config);
// The first non-loopback endpoint without its protection: a [publish] or [control] one
// without CURVE, an [http] one without TLS and a token (http_secured()).
std::optional<std::pair<std::string, std::string>> first_unprotected_endpoint(const DaemonConfig &config);
// Whether the config serves such an endpoint because allow_insecure_remote = true: polard
// then warns at every start and status says so.
bool insecure_remote(const DaemonConfig &config);

// The accepted plane names, in wire order.
const std::vector<std::string> &known_plane_names();

} // namespace polar
