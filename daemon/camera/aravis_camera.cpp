#include "camera/aravis_camera.h"

#include <arpa/inet.h>
#include <arv.h>
#include <dirent.h>
#include <fcntl.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <tuple>
#include <utility>

#include "camera/stream_socket_pin.h"
#include "camera/ptp_settings.h"
#include "camera/trigger_settings.h"
#include "camera/worker_channel.h"
#include "core/clock.h"

namespace polar::camera {
namespace {

std::string text(const char *s) { return s ? std::string(s) : std::string(); }

// Features that must be switched before a value sticks (auto modes override manual
// values; some cameras ignore AcquisitionFrameRate unless it is enabled).
void prepare_for(ArvCamera *camera, std::string_view feature) {
  GErrorSlot e;
  if (feature == "ExposureTime") {
    if (arv_camera_is_feature_available(camera, "ExposureAuto", nullptr))
      arv_camera_set_string(camera, "ExposureAuto", "Off", e.out());
  } else if (feature == "Gain") {
    if (arv_camera_is_feature_available(camera, "GainAuto", nullptr))
      arv_camera_set_string(camera, "GainAuto", "Off", e.out());
  } else if (feature == "AcquisitionFrameRate") {
    if (arv_camera_is_feature_available(camera, "AcquisitionFrameRateEnable", nullptr))
      arv_camera_set_boolean(camera, "AcquisitionFrameRateEnable", TRUE, e.out());
  }
}

// net.core.rmem_max caps the socket buffer Aravis asks for (SO_RCVBUF); a frame that does
// not fit is lost whenever the receiver thread is late. Warned once per payload size.
gint socket_buffer_bytes(std::uint64_t payload) {
  constexpr std::uint64_t kFloor = 1u << 20;
  constexpr std::uint64_t kMax = std::uint64_t(std::numeric_limits<gint>::max());
  return gint(std::min(std::max(payload * 2, kFloor), kMax));
}

void warn_if_socket_buffer_small(std::uint64_t payload, const LogFn &log) {
  static std::mutex mutex;
  static std::set<std::uint64_t> warned;
  std::ifstream in("/proc/sys/net/core/rmem_max");
  std::uint64_t rmem_max = 0;
  if (!(in >> rmem_max) || rmem_max >= payload + 65536)
    return;
  std::lock_guard lock(mutex);
  if (!warned.insert(payload).second)
    return;
  log(LogLevel::Warning, "net.core.rmem_max is " + std::to_string(rmem_max) + " bytes, less than one frame (" +
                             std::to_string(payload) +
                             " bytes): frames may time out unless Aravis uses its packet socket (needs "
                             "CAP_NET_RAW); raise it, e.g. sysctl -w net.core.rmem_max=" +
                             std::to_string(std::max<std::uint64_t>(payload * 2, 8u << 20)));
}

// The local IPv4 address whose subnet holds `device_ip` ("" if none). Aravis' discovery
// keeps, per device, the interface whose broadcast got the last answer; on a host where
// a camera answers broadcasts from several interfaces (a fake camera on loopback also
// answers the one sent from eth0) that can be an interface that cannot reach it.
std::string interface_for(const std::string &device_ip) {
  in_addr device{};
  if (::inet_pton(AF_INET, device_ip.c_str(), &device) != 1)
    return {};
  ifaddrs *addrs = nullptr;
  if (::getifaddrs(&addrs) != 0)
    return {};
  std::string found;
  for (ifaddrs *a = addrs; a && found.empty(); a = a->ifa_next) {
    if (!a->ifa_addr || !a->ifa_netmask || a->ifa_addr->sa_family != AF_INET)
      continue;
    const in_addr ip = reinterpret_cast<const sockaddr_in *>(a->ifa_addr)->sin_addr;
    const in_addr mask = reinterpret_cast<const sockaddr_in *>(a->ifa_netmask)->sin_addr;
    if ((ip.s_addr & mask.s_addr) == (device.s_addr & mask.s_addr)) {
      char text[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &ip, text, sizeof text);
      found = text;
    }
  }
  ::freeifaddrs(addrs);
  return found;
}

// Opens a discovered camera. GigE Vision cameras are opened from the interface on their
// subnet (see interface_for); anything else, or a camera outside every local subnet, by
// its Aravis device id.
ArvCamera *open_camera(const DiscoveredCamera &found, GErrorSlot &error) {
  if (found.protocol == "GigEVision") {
    const std::string local = interface_for(found.address);
    if (!local.empty()) {
      GObjectPtr<GInetAddress> interface_address(g_inet_address_new_from_string(local.c_str()));
      GObjectPtr<GInetAddress> device_address(g_inet_address_new_from_string(found.address.c_str()));
      if (interface_address && device_address) {
        GObjectPtr<ArvDevice> device(arv_gv_device_new(interface_address.get(), device_address.get(), error.out()));
        if (!device || error)
          return nullptr;
        // A camera served by this host itself (a fake camera on a non-loopback address)
        // streams through lo, where a packet socket on the named interface sees nothing.
        if (local == found.address && !found.address.starts_with("127."))
          arv_gv_device_set_stream_options(ARV_GV_DEVICE(device.get()), ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
        return arv_camera_new_with_device(device.get(), error.out()); // takes its own reference
      }
    }
  }
  return arv_camera_new(found.device_id.c_str(), error.out());
}

// This process' IPv4 UDP sockets: descriptor and inode.
std::vector<std::pair<int, ino_t>> udp_sockets() {
  std::vector<std::pair<int, ino_t>> found;
  DIR *dir = ::opendir("/proc/self/fd");
  if (!dir)
    return found;
  while (const dirent *entry = ::readdir(dir)) {
    char *end = nullptr;
    const long fd = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || fd == ::dirfd(dir))
      continue;
    struct stat st {};
    int domain = 0, type = 0;
    socklen_t length = sizeof domain;
    if (::fstat(int(fd), &st) != 0 || !S_ISSOCK(st.st_mode) ||
        ::getsockopt(int(fd), SOL_SOCKET, SO_DOMAIN, &domain, &length) != 0 || domain != AF_INET)
      continue;
    length = sizeof type;
    if (::getsockopt(int(fd), SOL_SOCKET, SO_TYPE, &type, &length) == 0 && type == SOCK_DGRAM)
      found.emplace_back(int(fd), st.st_ino);
  }
  ::closedir(dir);
  return found;
}

std::atomic<bool> control_release_enabled{false};

} // namespace

// GVCP WRITEREG_CMD: key 0x42, flags 0 (no acknowledge: nobody will read it), command
// 0x0082, length 8, req_id; then address and value, big-endian. Two of them, with
// different req_ids: a device may take a command repeating the previous req_id for a
// retransmission and not execute it again.
struct ControlRelease {
  UniqueFd socket; // a duplicate of Aravis' GVCP socket: the controller's address and port
  sockaddr_in camera{};
  std::array<std::array<std::uint8_t, 16>, 2> datagrams{};
};

namespace {

std::atomic<const ControlRelease *> armed_release{nullptr};

std::array<std::uint8_t, 16> write_register_datagram(std::uint16_t request_id, std::uint32_t address,
                                                     std::uint32_t value) {
  std::array<std::uint8_t, 16> d{0x42, 0x00, 0x00, 0x82, 0x00, 0x08};
  d[6] = std::uint8_t(request_id >> 8);
  d[7] = std::uint8_t(request_id);
  for (int i = 0; i < 4; ++i) {
    d[8 + i] = std::uint8_t(address >> (24 - 8 * i));
    d[12 + i] = std::uint8_t(value >> (24 - 8 * i));
  }
  return d;
}

// Aravis' GVCP socket for the device just opened: the one IPv4 UDP socket, bound, that
// appeared while the device was created (Aravis does not expose it). -1 when that is not
// one socket (another thread made one meanwhile): the release is then not armed.
int new_gvcp_socket(const std::vector<std::pair<int, ino_t>> &before) {
  int found = -1;
  for (const auto &entry : udp_sockets()) {
    // Not a structured binding: clang 14 (the fuzz build's) cannot capture one in a lambda.
    const int fd = entry.first;
    const ino_t inode = entry.second;
    if (std::any_of(before.begin(), before.end(), [&](const auto &b) { return b.second == inode; }))
      continue;
    sockaddr_in local{};
    socklen_t length = sizeof local;
    if (::getsockname(fd, reinterpret_cast<sockaddr *>(&local), &length) != 0 || local.sin_port == 0)
      continue;
    if (found >= 0)
      return -1;
    found = fd;
  }
  return found;
}

// Arms the crash release for a GigE Vision camera at `address` (IPv4) whose GVCP socket
// is `gvcp_fd`; nullptr when that fails.
std::unique_ptr<ControlRelease> arm_control_release(int gvcp_fd, const std::string &address) {
  auto release = std::make_unique<ControlRelease>();
  release->camera.sin_family = AF_INET;
  release->camera.sin_port = htons(3956); // GVCP
  if (gvcp_fd < 0 || ::inet_pton(AF_INET, address.c_str(), &release->camera.sin_addr) != 1)
    return nullptr;
  release->socket = UniqueFd(::fcntl(gvcp_fd, F_DUPFD_CLOEXEC, 3));
  if (!release->socket)
    return nullptr;
  constexpr std::uint32_t kControlChannelPrivilege = 0x0a00; // CCP
  release->datagrams = {write_register_datagram(0x7031, kControlChannelPrivilege, 0),
                        write_register_datagram(0x7032, kControlChannelPrivilege, 0)};
  armed_release.store(release.get(), std::memory_order_release);
  return release;
}

void disarm_control_release(const ControlRelease *release) {
  const ControlRelease *expected = release;
  // Only if still ours: a newer session may have armed its own.
  armed_release.compare_exchange_strong(expected, nullptr, std::memory_order_acq_rel);
}

} // namespace

void enable_control_release_on_crash() { control_release_enabled.store(true); }

void send_control_release() noexcept {
  // A release disarmed and freed meanwhile on another thread would make this fault; the
  // process dies of that signal just the same.
  const ControlRelease *release = armed_release.load(std::memory_order_acquire);
  if (!release)
    return;
  for (const auto &d : release->datagrams)
    ::sendto(release->socket.get(), d.data(), d.size(), MSG_DONTWAIT,
             reinterpret_cast<const sockaddr *>(&release->camera), sizeof release->camera);
}

std::vector<DiscoveredCamera> discover_cameras() {
  arv_update_device_list();
  std::vector<DiscoveredCamera> cameras;
  const unsigned n = arv_get_n_devices();
  for (unsigned i = 0; i < n; ++i)
    cameras.push_back({text(arv_get_device_id(i)), text(arv_get_device_serial_nbr(i)), text(arv_get_device_vendor(i)),
                       text(arv_get_device_model(i)), text(arv_get_device_address(i)),
                       text(arv_get_device_protocol(i))});
  return cameras;
}

ControlLostWatch::ControlLostWatch(GObject *device) : device_(device) {
  // A toggle reference: its notify tells when every other reference is gone.
  g_object_add_toggle_ref(device_, &ControlLostWatch::on_toggle, this);
  handler_ = g_signal_connect_data(device_, "control-lost", G_CALLBACK(&ControlLostWatch::on_control_lost), this,
                                   &ControlLostWatch::on_handler_released, GConnectFlags(0));
  if (handler_ == 0) // no such signal (GLib warned): nothing to drain
    handler_released_ = true;
}

ControlLostWatch::~ControlLostWatch() {
  disconnect();
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return last_reference_; });
  }
  // The last reference: finalising the device here joins Aravis' threads from outside.
  g_object_remove_toggle_ref(device_, &ControlLostWatch::on_toggle, this);
}

void ControlLostWatch::disconnect() {
  if (handler_ != 0) {
    g_signal_handler_disconnect(device_, handler_);
    handler_ = 0;
  }
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return handler_released_; });
}

void ControlLostWatch::on_control_lost(GObject *, gpointer self) {
  static_cast<ControlLostWatch *>(self)->fired_.store(true, std::memory_order_release);
}

// The notifies run on whichever thread let go; they signal while holding the mutex, so
// the waiter cannot destroy the watch under them.
void ControlLostWatch::on_handler_released(gpointer self, GClosure *) {
  auto *watch = static_cast<ControlLostWatch *>(self);
  std::lock_guard lock(watch->mutex_);
  watch->handler_released_ = true;
  watch->changed_.notify_all();
}

void ControlLostWatch::on_toggle(gpointer self, GObject *, gboolean is_last_ref) {
  auto *watch = static_cast<ControlLostWatch *>(self);
  std::lock_guard lock(watch->mutex_);
  watch->last_reference_ = is_last_ref;
  watch->changed_.notify_all();
}

AravisCamera::AravisCamera(GObjectPtr<ArvCamera> camera, LogFn log)
    : log_(log_or_default(std::move(log))), watch_(G_OBJECT(arv_camera_get_device(camera.get()))),
      camera_(std::move(camera)) {}

AravisCamera::~AravisCamera() {
  if (release_)
    disarm_control_release(release_.get());
  // First, so that no emission of control-lost still holds the device when the camera
  // lets go of it below.
  watch_.disconnect();
  stop_streaming();
  // Drops the camera's device reference; watch_, destroyed next, holds the last one and
  // finalises the device on this thread: that joins its heartbeat thread and leaves
  // control (GVCP writes that time out, with retries, when the camera is gone).
  camera_.reset();
}

Result<std::unique_ptr<AravisCamera>> AravisCamera::open(const CameraConfig &config, const LogFn &log) {
  const std::vector<DiscoveredCamera> cameras = discover_cameras();
  const auto match = std::find_if(cameras.begin(), cameras.end(),
                                  [&](const DiscoveredCamera &c) { return c.serial == config.serial; });
  if (match == cameras.end()) {
    std::string present;
    for (const auto &c : cameras)
      present += (present.empty() ? "" : ", ") + c.serial + " (" + c.device_id + ")";
    return Status::error("no camera with serial '" + config.serial +
                         "' found; present: " + (present.empty() ? std::string("none") : present));
  }

  GErrorSlot error;
  const bool arm = control_release_enabled.load() && match->protocol == "GigEVision";
  const std::vector<std::pair<int, ino_t>> sockets_before = arm ? udp_sockets() : std::vector<std::pair<int, ino_t>>{};
  ArvCamera *raw = open_camera(*match, error);
  if (!raw || error) {
    if (raw)
      g_object_unref(raw);
    return Status::error("cannot open camera '" + config.serial + "' (" + match->device_id + "); " + error.message());
  }
  std::unique_ptr<AravisCamera> self(new AravisCamera(adopt_gobject(raw), log));
  self->info_.device_id = match->device_id;
  self->info_.protocol = match->protocol;
  self->info_.address = match->address;

  ArvDevice *device = arv_camera_get_device(raw);

  // Discovery matched the serial, but the device at that address is what counts: two
  // devices on one address (an IP conflict, a second fake camera) would otherwise make us
  // configure a stranger.
  GErrorSlot serial_error;
  const std::string actual = text(arv_camera_get_device_serial_number(raw, serial_error.out()));
  if (actual != config.serial)
    return Status::error("the device at " + match->address + " reports serial '" + actual + "', not '" + config.serial +
                         "'; two devices answer on that address?");

  if (arv_camera_is_gv_device(raw)) {
    ArvGvDevice *gv = ARV_GV_DEVICE(device);
    GErrorSlot e;
    if (!arv_gv_device_is_controller(gv) && !arv_gv_device_take_control(gv, e.out()))
      return Status::error("camera '" + config.serial +
                           "' is controlled by another application (GigE Vision control privilege); " + e.message());
    if (arm) {
      self->release_ = arm_control_release(new_gvcp_socket(sockets_before), match->address);
      if (!self->release_)
        log(LogLevel::Debug, "camera '" + config.serial +
                                 "': Aravis' GVCP socket not found; a crash would leave the camera controlled until "
                                 "its heartbeat timeout");
    }
  }

  if (Status st = self->apply_config(config); !st)
    return st;
  return self;
}

const char *AravisCamera::camera_name(const FeatureSpec &spec) {
  for (std::string_view name : spec.camera_names) {
    if (name.empty())
      continue;
    // The names are string literals (NUL-terminated).
    if (arv_camera_is_feature_available(camera_.get(), name.data(), nullptr))
      return name.data();
  }
  return nullptr;
}

Status AravisCamera::apply_config(const CameraConfig &config) {
  ArvCamera *cam = camera_.get();
  {
    // A previous client may have left it streaming (a crash); geometry is locked then.
    GErrorSlot e;
    arv_camera_stop_acquisition(cam, e.out());
    arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, e.out());
  }
  const auto spec = [](std::string_view name) { return *find_allowed_feature(name); };
  if (config.pixel_format)
    if (Status st = apply_setting("pixel_format", spec("PixelFormat"), *config.pixel_format); !st)
      return st;
  // The flips default to false (config/daemon_config.h): a camera without the feature is
  // unflipped already; only an asked-for flip it cannot do is an error.
  for (const auto &[key, name, flip] : {std::tuple("reverse_x", "ReverseX", config.reverse_x),
                                        std::tuple("reverse_y", "ReverseY", config.reverse_y)})
    if (flip && (*flip || camera_name(spec(name))))
      if (Status st = apply_setting(key, spec(name), *flip); !st)
        return st;
  if (Status st = apply_region(config); !st)
    return st;
  // The longest exposure depends on the frame rate and the highest frame rate on the
  // exposure; when the exposure does not fit the current rate, set the rate first.
  bool rate_done = false;
  if (config.exposure_us) {
    Status st = apply_setting("exposure_us", spec("ExposureTime"), *config.exposure_us);
    if (!st && config.frame_rate) {
      if (Status rate = apply_setting("frame_rate", spec("AcquisitionFrameRate"), *config.frame_rate); !rate)
        return rate;
      rate_done = true;
      st = apply_setting("exposure_us", spec("ExposureTime"), *config.exposure_us);
    }
    if (!st)
      return st;
  }
  if (config.gain_db)
    if (Status st = apply_setting("gain_db", spec("Gain"), *config.gain_db); !st)
      return st;
  if (config.frame_rate && !rate_done)
    if (Status st = apply_setting("frame_rate", spec("AcquisitionFrameRate"), *config.frame_rate); !st)
      return st;
  if (Status st = apply_trigger(cam, config.trigger); !st)
    return st;
  if (Status st = apply_ptp(cam, config.ptp); !st)
    return st;
  if (arv_camera_is_gv_device(cam))
    if (Status st = configure_packet_size(config.packet_size); !st)
      return st;
  read_info();
  if (Status st = refresh_geometry(); !st)
    return st;
  refresh_settings();
  return {};
}

Status AravisCamera::apply_region(const CameraConfig &config) {
  // The largest Width is SensorWidth - OffsetX (likewise for Height), so offsets go to 0
  // first and to their value last; the order arv_camera_set_region uses too.
  struct Step {
    const char *key;
    const char *feature;
    std::optional<int> value;
  };
  const Step offsets[] = {{"offset_x", "OffsetX", config.offset_x}, {"offset_y", "OffsetY", config.offset_y}};
  for (const Step &s : offsets) {
    if (!s.value)
      continue;
    if (const char *name = camera_name(*find_allowed_feature(s.feature))) {
      GErrorSlot e;
      arv_camera_set_integer(camera_.get(), name, 0, e.out());
    }
  }
  const Step steps[] = {{"width", "Width", config.width},
                        {"height", "Height", config.height},
                        {"offset_x", "OffsetX", config.offset_x},
                        {"offset_y", "OffsetY", config.offset_y}};
  for (const Step &s : steps) {
    if (!s.value)
      continue;
    const FeatureSpec &spec = *find_allowed_feature(s.feature);
    if (*s.value == 0 && std::string_view(s.key).starts_with("offset") && camera_name(spec) == nullptr)
      continue; // no offset feature, and none asked for
    if (Status st = apply_setting(s.key, spec, std::int64_t(*s.value)); !st)
      return st;
  }
  return {};
}

Status AravisCamera::apply_setting(const char *key, const FeatureSpec &spec, const FeatureValue &value) {
  FeatureResult<FeatureValue> r = set_feature(spec, value);
  if (is_error(r)) {
    std::string shown = feature_value_text(value);
    if (std::holds_alternative<std::string>(value))
      shown = std::get<std::string>(value); // as written in the key file
    return Status::error("[camera] " + std::string(key) + "=" + shown + ": " + error_of(r).message);
  }
  return {};
}

Status AravisCamera::configure_packet_size(int packet_size) {
  ArvCamera *cam = camera_.get();
  GErrorSlot e;
  if (packet_size > 0) {
    gint64 min = 0, max = 0;
    arv_camera_get_integer_bounds(cam, "GevSCPSPacketSize", &min, &max, e.out());
    if (!e && (packet_size < min || packet_size > max))
      return Status::error("[camera] packet_size=" + std::to_string(packet_size) + ": the camera accepts " +
                           std::to_string(min) + ".." + std::to_string(max) + " bytes, or 0 to negotiate");
    arv_camera_gv_set_packet_size(cam, packet_size, e.out());
    if (e)
      return Status::error("[camera] packet_size=" + std::to_string(packet_size) +
                           ": the camera rejected it: " + e.message());
    // Keep the configured size; Aravis would otherwise re-negotiate at stream creation.
    arv_camera_gv_set_packet_size_adjustment(cam, ARV_GV_PACKET_SIZE_ADJUSTMENT_NEVER);
  } else {
    arv_camera_gv_auto_packet_size(cam, e.out());
    if (e)
      log_(LogLevel::Warning, "camera '" + info_.device_id + "': packet size negotiation failed (" + e.message() +
                                  "); keeping the camera's packet size");
  }
  info_.packet_size = arv_camera_gv_get_packet_size(cam, e.out());
  return {};
}

void AravisCamera::read_info() {
  ArvCamera *cam = camera_.get();
  GErrorSlot e;
  info_.vendor = text(arv_camera_get_vendor_name(cam, e.out()));
  info_.model = text(arv_camera_get_model_name(cam, e.out()));
  info_.serial = text(arv_camera_get_device_serial_number(cam, e.out()));
  if (arv_camera_is_feature_available(cam, "DeviceFirmwareVersion", nullptr))
    info_.firmware_version = text(arv_camera_get_string(cam, "DeviceFirmwareVersion", e.out()));
  gint w = 0, h = 0;
  arv_camera_get_sensor_size(cam, &w, &h, e.out());
  if (!e) {
    info_.sensor_width = w;
    info_.sensor_height = h;
  }
  info_.has_temperature = arv_camera_is_feature_available(cam, "DeviceTemperature", nullptr);
}

Status AravisCamera::refresh_geometry() {
  ArvCamera *cam = camera_.get();
  GErrorSlot e;
  FrameGeometry g;
  arv_camera_get_region(cam, &g.offset_x, &g.offset_y, &g.width, &g.height, e.out());
  if (e)
    return e.status("cannot read the image region (OffsetX/OffsetY/Width/Height) of camera '" + info_.serial + "'");
  if (arv_camera_is_feature_available(cam, "ReverseX", nullptr))
    g.reverse_x = arv_camera_get_boolean(cam, "ReverseX", e.out());
  if (arv_camera_is_feature_available(cam, "ReverseY", nullptr))
    g.reverse_y = arv_camera_get_boolean(cam, "ReverseY", e.out());
  const std::string format = text(arv_camera_get_pixel_format_as_string(cam, e.out()));
  if (e)
    return e.status("cannot read PixelFormat of camera '" + info_.serial + "'");
  pixel_format_code_ = std::int64_t(arv_camera_get_pixel_format(cam, e.out()));
  Result<const PixelFormatInfo *> info = find_pixel_format(format);
  if (!info)
    return Status::error("camera '" + info_.serial + "' delivers pixel format '" + format +
                         "', which polard does not decode; set [camera] pixel_format= (" + info.message() + ")");
  g.format = *info;
  g.phase = MosaicPhase::for_region(g.offset_x, g.offset_y, g.width, g.height, g.reverse_x, g.reverse_y);
  geometry_ = g;
  payload_ = arv_camera_get_payload(cam, e.out());
  return {};
}

void AravisCamera::refresh_settings() {
  ArvCamera *cam = camera_.get();
  GErrorSlot e;
  exposure_us_ = arv_camera_is_exposure_time_available(cam, nullptr) ? arv_camera_get_exposure_time(cam, e.out()) : 0;
  if (e)
    exposure_us_ = 0;
  gain_db_ = arv_camera_is_gain_available(cam, nullptr) ? arv_camera_get_gain(cam, e.out()) : 0;
  if (e)
    gain_db_ = 0;
  frame_rate_ = arv_camera_is_frame_rate_available(cam, nullptr) ? arv_camera_get_frame_rate(cam, e.out()) : 0;
  if (e)
    frame_rate_ = 0;
}

std::optional<double> AravisCamera::read_temperature_c() {
  if (!info_.has_temperature)
    return std::nullopt;
  GErrorSlot e;
  const double t = arv_camera_get_float(camera_.get(), "DeviceTemperature", e.out());
  if (e)
    return std::nullopt;
  return t;
}

std::optional<PtpReading> AravisCamera::read_ptp() { return camera::read_ptp(camera_.get()); }

FeatureResult<FeatureBounds> AravisCamera::feature_bounds(const FeatureSpec &spec) {
  ArvCamera *cam = camera_.get();
  const char *name = camera_name(spec);
  if (!name)
    return FeatureError{FeatureErrorCode::UnknownFeature, std::string(spec.name),
                        std::string(spec.name) + ": camera '" + info_.serial + "' does not implement this feature"};
  FeatureBounds b;
  GErrorSlot e;
  switch (spec.type) {
  case FeatureType::Integer: {
    gint64 min = 0, max = 0;
    arv_camera_get_integer_bounds(cam, name, &min, &max, e.out());
    b.int_min = min;
    b.int_max = max;
    if (!e) {
      GErrorSlot inc_error;
      const gint64 inc = arv_camera_get_integer_increment(cam, name, inc_error.out());
      b.int_increment = inc_error || inc < 1 ? 1 : inc;
    }
    break;
  }
  case FeatureType::Float:
    arv_camera_get_float_bounds(cam, name, &b.float_min, &b.float_max, e.out());
    break;
  case FeatureType::Boolean:
  case FeatureType::Command:
    break;
  case FeatureType::Enumeration: {
    guint n = 0;
    GFreePtr<const char *> entries(arv_camera_dup_available_enumerations_as_strings(cam, name, &n, e.out()));
    for (guint i = 0; entries && i < n; ++i) {
      const std::string entry = text(entries.get()[i]);
      // PixelFormat: only what we decode can be chosen.
      if (spec.name == "PixelFormat" && !find_pixel_format(entry))
        continue;
      b.entries.push_back(entry);
    }
    break;
  }
  }
  if (e)
    return FeatureError{FeatureErrorCode::CameraError, std::string(spec.name),
                        std::string(spec.name) + ": cannot read its bounds from the camera: " + e.message()};
  return b;
}

FeatureResult<FeatureValue> AravisCamera::get_feature(const FeatureSpec &spec) {
  ArvCamera *cam = camera_.get();
  const char *name = camera_name(spec);
  if (!name)
    return FeatureError{FeatureErrorCode::UnknownFeature, std::string(spec.name),
                        std::string(spec.name) + ": camera '" + info_.serial + "' does not implement this feature"};
  GErrorSlot e;
  FeatureValue value;
  switch (spec.type) {
  case FeatureType::Integer:
    value = std::int64_t(arv_camera_get_integer(cam, name, e.out()));
    break;
  case FeatureType::Float:
    value = arv_camera_get_float(cam, name, e.out());
    break;
  case FeatureType::Boolean:
    value = bool(arv_camera_get_boolean(cam, name, e.out()));
    break;
  case FeatureType::Enumeration:
    value = text(arv_camera_get_string(cam, name, e.out()));
    break;
  case FeatureType::Command:
    return command_read_error(spec);
  }
  if (e)
    return FeatureError{FeatureErrorCode::CameraError, std::string(spec.name),
                        std::string(spec.name) + ": cannot read it from the camera: " + e.message()};
  return value;
}

FeatureResult<FeatureValue> AravisCamera::set_feature(const FeatureSpec &spec, const FeatureValue &value) {
  FeatureResult<FeatureBounds> bounds = feature_bounds(spec);
  if (is_error(bounds))
    return error_of(bounds);
  FeatureResult<FeatureValue> checked = validate_feature_value(spec, value_of(bounds), value);
  if (is_error(checked))
    return checked;
  const FeatureValue &v = value_of(checked);

  ArvCamera *cam = camera_.get();
  const char *name = camera_name(spec);
  prepare_for(cam, spec.name);
  GErrorSlot e;
  switch (spec.type) {
  case FeatureType::Integer:
    arv_camera_set_integer(cam, name, std::get<std::int64_t>(v), e.out());
    break;
  case FeatureType::Float:
    arv_camera_set_float(cam, name, std::get<double>(v), e.out());
    break;
  case FeatureType::Boolean:
    arv_camera_set_boolean(cam, name, std::get<bool>(v) ? TRUE : FALSE, e.out());
    break;
  case FeatureType::Enumeration:
    arv_camera_set_string(cam, name, std::get<std::string>(v).c_str(), e.out());
    break;
  case FeatureType::Command:
    arv_camera_execute_command(cam, name, e.out());
    if (e)
      break;
    return v; // changes no setting: nothing to read back
  }
  if (e)
    return FeatureError{FeatureErrorCode::CameraError, std::string(spec.name),
                        std::string(spec.name) + ": the camera rejected " + feature_value_text(v) + ": " + e.message()};
  if (spec.geometry) {
    if (Status st = refresh_geometry(); !st)
      return FeatureError{FeatureErrorCode::CameraError, std::string(spec.name), st.message()};
  } else {
    refresh_settings();
  }
  return get_feature(spec);
}

Status AravisCamera::start_streaming(int buffers) {
  if (stream_)
    return {};
  ArvCamera *cam = camera_.get();
  GErrorSlot e;
  payload_ = arv_camera_get_payload(cam, e.out());
  if (e || payload_ == 0)
    return Status::error("cannot read PayloadSize of camera '" + info_.serial + "'; " + e.message());
  // A camera that tells its stream source port gets a stream socket that accepts nothing
  // else (stream_socket_pin.h); that needs Aravis' plain UDP socket, not its packet socket.
  const std::optional<std::uint16_t> source_port = stream_source_port();
  if (source_port)
    arv_camera_gv_set_stream_options(cam, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  ArvStream *stream = arv_camera_create_stream(cam, nullptr, nullptr, e.out());
  if (!stream || e) {
    if (stream)
      g_object_unref(stream);
    return Status::error("cannot create the stream of camera '" + info_.serial + "'; " + e.message());
  }
  stream_.reset(stream);
  if (ARV_IS_GV_STREAM(stream)) {
    // The kernel's default socket buffer holds a fraction of a frame: most frames would time
    // out. Aravis' AUTO sizes it to one payload, which for a frame of a few packets holds
    // fewer packets than the frame has once the kernel charges each packet's overhead (every
    // frame incomplete: CameraSupervisorTest.FramesOfAFewPacketsStream). So: twice the
    // payload, at least 1 MiB; the kernel caps it at net.core.rmem_max.
    g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                 socket_buffer_bytes(payload_), nullptr);
    warn_if_socket_buffer_small(payload_, log_);
    const std::uint16_t local_port = arv_gv_stream_get_port(ARV_GV_STREAM(stream));
    Status pinned = source_port ? pin_stream_socket(local_port, info_.address, *source_port)
                                : Status::error("the camera does not report its stream source port (GigE Vision "
                                                "register SCSP0)");
    if (pinned)
      log_(LogLevel::Debug, "camera '" + info_.serial + "': stream port " + std::to_string(local_port) +
                                " accepts packets from " + info_.address + ":" + std::to_string(*source_port) + " only");
    else
      log_(LogLevel::Warning, "camera '" + info_.serial + "': " + pinned.message() + "; stream port " +
                                  std::to_string(local_port) + " accepts packets from any sender");
  }
  for (int i = 0; i < std::max(buffers, 1); ++i)
    arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload_));
  arv_camera_start_acquisition(cam, e.out());
  if (e) {
    stop_streaming();
    return Status::error("camera '" + info_.serial + "' did not start acquisition; " + e.message());
  }
  return {};
}

std::optional<std::uint16_t> AravisCamera::stream_source_port() {
  ArvDevice *device = arv_camera_get_device(camera_.get());
  if (!ARV_IS_GV_DEVICE(device))
    return std::nullopt;
  GErrorSlot e;
  guint32 value = 0;
  if (!arv_device_read_register(device, kStreamChannelSourcePortRegister, &value, e.out()) || e)
    return std::nullopt;
  const auto port = std::uint16_t(value & 0xFFFF);
  return port ? std::optional<std::uint16_t>(port) : std::nullopt;
}

void AravisCamera::stop_streaming() {
  if (!stream_)
    return;
  // Required before releasing a stream (signals could otherwise fire into a dying object).
  arv_stream_set_emit_signals(stream_.get(), FALSE);
  if (!lost_) {
    GErrorSlot e;
    arv_camera_stop_acquisition(camera_.get(), e.out());
  }
  stream_.reset(); // joins the receiver thread and frees the buffers
}

BufferOutcome AravisCamera::next_buffer(RawFrame &frame, std::chrono::microseconds timeout) {
  if (!stream_)
    return BufferOutcome::None;
  ArvStream *stream = stream_.get();
  ArvBuffer *buffer = arv_stream_timeout_pop_buffer(stream, guint64(std::max<std::int64_t>(timeout.count(), 0)));
  if (!buffer)
    return BufferOutcome::None;
  last_buffer_frame_id_ = arv_buffer_get_frame_id(buffer);
  // Whatever happens below, the buffer goes back to the stream's pool.
  struct Requeue {
    ArvStream *stream;
    ArvBuffer *buffer;
    ~Requeue() { arv_stream_push_buffer(stream, buffer); }
  } requeue{stream, buffer};

  switch (arv_buffer_get_status(buffer)) {
  case ARV_BUFFER_STATUS_SUCCESS:
    break;
  case ARV_BUFFER_STATUS_MISSING_PACKETS:
    return BufferOutcome::Incomplete;
  case ARV_BUFFER_STATUS_TIMEOUT:
    return BufferOutcome::Timeout;
  default:
    return BufferOutcome::Other;
  }
  const ArvBufferPayloadType type = arv_buffer_get_payload_type(buffer);
  if (type != ARV_BUFFER_PAYLOAD_TYPE_IMAGE && type != ARV_BUFFER_PAYLOAD_TYPE_EXTENDED_CHUNK_DATA)
    return BufferOutcome::Other;
  const FrameGeometry &g = geometry_;
  if (arv_buffer_get_image_width(buffer) != g.width || arv_buffer_get_image_height(buffer) != g.height ||
      std::int64_t(arv_buffer_get_image_pixel_format(buffer)) != pixel_format_code_)
    return BufferOutcome::Mismatch;

  std::size_t size = 0;
  const auto *data = static_cast<const std::uint8_t *>(arv_buffer_get_image_data(buffer, &size));
  gint x_padding = 0, y_padding = 0;
  arv_buffer_get_image_padding(buffer, &x_padding, &y_padding);
  const std::size_t bytes = image_bytes(*g.format, g.width, g.height);
  if (!data)
    return BufferOutcome::Other;
  if (x_padding <= 0) {
    if (size < bytes)
      return BufferOutcome::Mismatch;
    frame.data.resize(bytes);
    std::memcpy(frame.data.data(), data, bytes);
  } else {
    // Padded lines: only formats whose lines are whole bytes can be unpadded.
    const std::size_t row = image_bytes(*g.format, g.width, 1);
    const std::size_t stride = row + std::size_t(x_padding);
    if (row * std::size_t(g.height) != bytes || size < stride * std::size_t(g.height - 1) + row)
      return BufferOutcome::Mismatch;
    frame.data.resize(bytes);
    for (int y = 0; y < g.height; ++y)
      std::memcpy(frame.data.data() + std::size_t(y) * row, data + std::size_t(y) * stride, row);
  }
  frame.frame_id = arv_buffer_get_frame_id(buffer);
  frame.timestamp_ns = arv_buffer_get_timestamp(buffer);
  frame.host_timestamp_ns = arv_buffer_get_system_timestamp(buffer);
  if (frame.host_timestamp_ns == 0)
    frame.host_timestamp_ns = realtime_ns();
  frame.geometry = g;
  frame.exposure_us = exposure_us_;
  frame.gain_db = gain_db_;
  return BufferOutcome::Good;
}

StreamStatistics AravisCamera::stream_statistics() const {
  StreamStatistics s;
  if (!stream_)
    return s;
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_.get(), &completed, &failures, &underruns);
  s.completed = completed;
  s.failures = failures;
  s.underruns = underruns;
  return s;
}

} // namespace polar::camera
