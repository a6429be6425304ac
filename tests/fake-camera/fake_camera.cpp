#include "fake_camera.h"

#include <algorithm>
#include <arpa/inet.h>
#include <arv.h>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <glib/gstdio.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <optional>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "frame_index.h"
#include "register_map.h"
#include "scene/sensor_region.h"

namespace polar::fake_camera {
namespace {

// Sensor temperature: starts at room temperature plus electronics, warms while streaming.
constexpr double kIdleTemperatureC = 35.0;
constexpr double kWarmUpC = 10.0;
constexpr double kWarmUpTimeConstantS = 120.0;

struct InterfaceInfo {
  std::string name;
  std::string ipv4;
};

std::vector<InterfaceInfo> ipv4_interfaces() {
  std::vector<InterfaceInfo> list;
  ifaddrs *addrs = nullptr;
  if (::getifaddrs(&addrs) != 0)
    return list;
  for (ifaddrs *a = addrs; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET)
      continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto *sin = reinterpret_cast<const sockaddr_in *>(a->ifa_addr);
    ::inet_ntop(AF_INET, &sin->sin_addr, text, sizeof text);
    list.push_back({a->ifa_name, text});
  }
  ::freeifaddrs(addrs);
  return list;
}

// A temporary file holding the GenICam XML: ArvGvFakeCamera reads its description from a
// file once, while it is constructed.
class TemporaryFile {
public:
  static Result<TemporaryFile> create(const std::string &contents) {
    GError *error = nullptr;
    gchar *path = nullptr;
    const int fd = g_file_open_tmp("polar-fake-camera-XXXXXX.xml", &path, &error);
    if (fd < 0) {
      std::string message = "cannot create a temporary file for the GenICam XML: ";
      message += error ? error->message : "unknown error";
      g_clear_error(&error);
      return Status::error(message);
    }
    TemporaryFile file(path);
    g_free(path);
    std::size_t written = 0;
    while (written < contents.size()) {
      const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
      if (n <= 0) {
        ::close(fd);
        return Status::error("cannot write the GenICam XML to " + file.path_);
      }
      written += std::size_t(n);
    }
    ::close(fd);
    return file;
  }
  TemporaryFile(TemporaryFile &&other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  ~TemporaryFile() {
    if (!path_.empty())
      g_unlink(path_.c_str());
  }
  const std::string &path() const { return path_; }

private:
  explicit TemporaryFile(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

constexpr std::uint16_t kGvcpPort = 3956;

std::optional<std::string> interface_ipv4(const std::string &name) {
  for (const auto &i : ipv4_interfaces())
    if (i.name == name || i.ipv4 == name)
      return i.ipv4;
  return std::nullopt;
}

sockaddr_in udp_address(const std::string &ipv4, std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  ::inet_pton(AF_INET, ipv4.c_str(), &a.sin_addr);
  return a;
}

// Whether a UDP socket could bind ipv4:port exclusively right now.
bool udp_port_free(const std::string &ipv4, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0)
    return true; // cannot tell; the ownership check after start-up decides
  const sockaddr_in a = udp_address(ipv4, port);
  const bool free = ::bind(fd, reinterpret_cast<const sockaddr *>(&a), sizeof a) == 0;
  ::close(fd);
  return free;
}

// Whether this process holds a UDP socket bound to ipv4:port. ArvGvFakeCamera reports
// itself running even when its GVCP bind failed (it then answers discovery broadcasts
// while another camera answers the control traffic), so we look for the socket.
// The local addresses of this process's IPv4 UDP sockets.
std::vector<sockaddr_in> own_udp_sockets() {
  std::vector<sockaddr_in> sockets;
  const int max_fd = std::min(::getdtablesize(), 65536);
  for (int fd = 0; fd < max_fd; ++fd) {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd, reinterpret_cast<sockaddr *>(&a), &len) != 0 || a.sin_family != AF_INET)
      continue;
    int type = 0;
    socklen_t type_len = sizeof type;
    if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &type_len) == 0 && type == SOCK_DGRAM)
      sockets.push_back(a);
  }
  return sockets;
}

bool process_owns_udp_socket(const std::string &ipv4, std::uint16_t port) {
  const sockaddr_in want = udp_address(ipv4, port);
  for (const sockaddr_in &a : own_udp_sockets())
    if (a.sin_port == want.sin_port && a.sin_addr.s_addr == want.sin_addr.s_addr)
      return true;
  return false;
}

// The port of the process's one UDP socket bound to `ipv4` other than `except_port`:
// ArvGvFakeCamera's GVSP socket, which it binds to an ephemeral port and does not report.
std::optional<std::uint16_t> other_udp_port(const std::string &ipv4, std::uint16_t except_port) {
  const sockaddr_in want = udp_address(ipv4, except_port);
  std::optional<std::uint16_t> found;
  for (const sockaddr_in &a : own_udp_sockets()) {
    if (a.sin_addr.s_addr != want.sin_addr.s_addr || a.sin_port == want.sin_port)
      continue;
    if (found)
      return std::nullopt; // more than one: we cannot tell which one streams
    found = ntohs(a.sin_port);
  }
  return found;
}

int default_render_threads() {
  const unsigned n = std::thread::hardware_concurrency();
  return int(std::clamp(n, 1u, 8u));
}

} // namespace

Status check_interface(const std::string &name) {
  const auto interfaces = ipv4_interfaces();
  const bool known = std::any_of(interfaces.begin(), interfaces.end(),
                                 [&](const InterfaceInfo &i) { return i.name == name || i.ipv4 == name; });
  if (known)
    return {};
  std::string present;
  for (const auto &i : interfaces)
    present += (present.empty() ? "" : ", ") + i.name + " (" + i.ipv4 + ")";
  return Status::error("option --interface: '" + name +
                       "' is not an IPv4 network interface name or address here; accepted: " +
                       (present.empty() ? std::string("none found") : present));
}

FakeCamera::FakeCamera(const FakeCameraOptions &options, const scene::Scene &scene,
                       std::unique_ptr<RecordingReplay> replay, std::optional<scene::LcdScreenLink> screen)
    : options_(options),
      renderer_(scene, options.render_threads > 0 ? options.render_threads : default_render_threads(),
                options.prerender),
      replay_(std::move(replay)), screen_(std::move(screen)), clock_start_host_ns_(host_realtime_ns()),
      clock_(options, clock_start_host_ns_) {
  // A replay's sensor is its window shifted by the recorded phase (OffsetX/Y = dx/dy), so
  // that WidthMax/HeightMax are the recorded size.
  sensor_width_ = replay_ ? replay_->info().width + replay_->info().phase.dx : scene.sensor_width();
  sensor_height_ = replay_ ? replay_->info().height + replay_->info().phase.dy : scene.sensor_height();
}

Result<std::unique_ptr<FakeCamera>> FakeCamera::start(const FakeCameraOptions &options, const scene::Scene &scene,
                                                      const std::string &genicam_xml,
                                                      std::unique_ptr<RecordingReplay> replay,
                                                      std::optional<scene::LcdScreenLink> screen) {
  const auto ipv4 = interface_ipv4(options.interface_name);
  if (!ipv4)
    return check_interface(options.interface_name);
  const std::string port_taken = "cannot serve on " + *ipv4 + " (interface " + options.interface_name +
                                 "): the GigE Vision control port " + std::to_string(kGvcpPort) +
                                 " is taken (another fake camera is probably serving on that address)";
  if (!udp_port_free(*ipv4, kGvcpPort))
    return Status::error(port_taken);

  auto xml_file = TemporaryFile::create(genicam_xml);
  if (!xml_file)
    return xml_file.status();

  std::unique_ptr<FakeCamera> self(new FakeCamera(options, scene, std::move(replay), std::move(screen)));
  // The loss ratio is a construct property, so the stream thread never sees it change
  // under it; later changes (stalls) happen on that thread.
  self->gv_camera_ = ARV_GV_FAKE_CAMERA(g_object_new(ARV_TYPE_GV_FAKE_CAMERA, "interface-name",
                                                     options.interface_name.c_str(), "serial-number",
                                                     options.serial.c_str(), "genicam-filename",
                                                     xml_file->path().c_str(), "gvsp-lost-ratio",
                                                     options.lost_ratio, nullptr));
  self->applied_lost_ratio_ = options.lost_ratio;
  if (!arv_gv_fake_camera_is_running(self->gv_camera_) || !process_owns_udp_socket(*ipv4, kGvcpPort))
    return Status::error(port_taken);
  self->camera_ = arv_gv_fake_camera_get_fake_camera(self->gv_camera_);
  std::size_t xml_size = 0;
  if (!arv_fake_camera_get_genicam_xml(self->camera_, &xml_size) || xml_size != genicam_xml.size())
    return Status::error("ArvGvFakeCamera did not load the GenICam XML from " + xml_file->path());

  self->initialise_registers();
  if (const auto gvsp_port = other_udp_port(*ipv4, kGvcpPort); gvsp_port && !options.hide_stream_source_port)
    self->write_register(reg::kStreamChannelSourcePort, *gvsp_port);
  auto triggers = TriggerScheduler::start(self->camera_, options, self->clock_);
  if (!triggers)
    return triggers.status();
  self->triggers_ = std::move(*triggers);
  arv_fake_camera_set_fill_pattern(self->camera_, &FakeCamera::fill_pattern_callback, self.get());
  return self;
}

FakeCamera::~FakeCamera() {
  // g_object_set() takes a temporary reference: if the camera thread did that while we
  // drop the last one, the object would be finalised on its own thread (which then joins
  // itself). So first make sure the callback will not touch the object again.
  {
    std::lock_guard lock(property_mutex_);
    stopping_ = true;
  }
  // The trigger thread uses the registers: it stops first (its object stays for the fill
  // callback). Then this joins the camera thread (a callback in progress finishes its
  // frame), and the render worker stops with the renderer member.
  if (triggers_)
    triggers_->stop();
  if (gv_camera_)
    g_object_unref(gv_camera_);
}

void FakeCamera::write_register(std::uint32_t address, std::uint32_t value) {
  arv_fake_camera_write_register(camera_, address, value);
}

std::uint32_t FakeCamera::read_register(std::uint32_t address) const {
  guint32 value = 0;
  arv_fake_camera_read_register(camera_, address, &value);
  return value;
}

void FakeCamera::write_string(std::uint32_t address, std::uint32_t length, const std::string &text) {
  std::vector<char> field(length, '\0');
  std::memcpy(field.data(), text.data(), std::min<std::size_t>(text.size(), length - 1));
  arv_fake_camera_write_memory(camera_, address, length, field.data());
}

void FakeCamera::initialise_registers() {
  write_string(reg::kVendorName, reg::kStringLength, "polard");
  write_string(reg::kModelName, reg::kStringLength, "PolarFake IMX250MZR");
  write_string(reg::kFirmwareVersion, reg::kStringLength, std::string("polar-fake-camera ") + POLAR_VERSION);
  write_string(reg::kSensorName, reg::kStringLength, "Sony IMX250MZR");
  write_string(reg::kManufacturerInfo, 48, replay_ ? "polard recording replay" : "polard synthetic polarization scenes");
  write_string(reg::kSceneName, reg::kStringLength, replay_ ? "replay" : options_.scene);
  write_register(reg::kSceneSeedHigh, std::uint32_t(options_.seed >> 32));
  write_register(reg::kSceneSeedLow, std::uint32_t(options_.seed));

  write_register(reg::kSensorWidth, std::uint32_t(sensor_width_));
  write_register(reg::kSensorHeight, std::uint32_t(sensor_height_));
  write_register(reg::kWidth, std::uint32_t(options_.width));
  write_register(reg::kHeight, std::uint32_t(options_.height));
  write_register(reg::kOffsetX, std::uint32_t(options_.offset_x));
  write_register(reg::kOffsetY, std::uint32_t(options_.offset_y));
  write_register(reg::kReverseX, 0);
  write_register(reg::kReverseY, 0);
  write_register(reg::kPixelFormat, *pixel_format_code(options_.pixel_format));
  write_register(reg::kFramePeriodUs, std::uint32_t(std::lround(1e6 / options_.fps)));
  write_register(reg::kFrameRateEnable, 1);
  // A replay shows the first frame's recorded exposure and gain (within the XML's ranges);
  // the frames are served as recorded whatever a client sets.
  const double exposure_us = replay_ ? std::clamp(replay_->info().exposure_us, 20.0, 1e6) : kNominalExposureUs;
  const double gain_db = replay_ ? std::clamp(replay_->info().gain_db, 0.0, 48.0) : 0.0;
  write_register(reg::kExposureUs, std::uint32_t(std::lround(exposure_us)));
  write_register(reg::kGainCentiDb, std::uint32_t(std::lround(gain_db * 100)));
  write_register(reg::kGainMode, 1); // GainAuto Off
  write_register(reg::kTemperatureMilliC, std::uint32_t(std::lround(kIdleTemperatureC * 1000)));
  write_register(reg::kFrameIndexHigh, 0);
  write_register(reg::kFrameIndexLow, 0);
  write_register(reg::kTriggerSource, 0); // Line0
  write_register(reg::kTriggerActivation, 0); // RisingEdge
  write_register(reg::kTriggerDelayUs, 0);
  write_register(reg::kTriggerSoftware, 0);
  write_register(reg::kPtpEnable, 0);
  write_register(reg::kPtpStatus, std::uint32_t(PtpStatus::Disabled));
  write_register(reg::kPtpOffsetFromMasterNs, 0);
  write_register(reg::kPtpDataSetLatch, 0);
}

std::string FakeCamera::address() const {
  std::uint8_t bytes[4] = {};
  arv_fake_camera_read_memory(camera_, reg::kCurrentIpAddress, sizeof bytes, bytes);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, bytes, text, sizeof text);
  return text;
}

FakeCameraStats FakeCamera::stats() const {
  FakeCameraStats s;
  s.frames_produced = frames_produced_.load();
  s.frames_sent = frames_sent_.load();
  s.frames_failed = frames_failed_.load();
  s.last_index = last_index_.load();
  s.last_render_ms = renderer_.last_render_ms();
  s.prerendered = renderer_.prerendered();
  s.replay_ended = replay_ended_.load();
  if (triggers_) {
    const TriggerStats t = triggers_->stats();
    s.triggers_accepted = t.accepted;
    s.triggers_rejected = t.rejected;
    s.triggers_overlapped = t.overlapped;
  }
  if (replay_) {
    s.last_render_ms = replay_->last_read_ms();
    s.replay_waits = replay_->waits();
  }
  return s;
}

CaptureSettings FakeCamera::read_settings() const {
  CaptureSettings s;
  // Registers are raw 32-bit values anyone can write; out-of-range ones make the region
  // invalid (negative or too large), which the renderer refuses.
  auto as_int = [](std::uint32_t v) { return v > 0x7fffffffu ? -1 : int(v); };
  s.region.offset_x = as_int(read_register(reg::kOffsetX));
  s.region.offset_y = as_int(read_register(reg::kOffsetY));
  s.region.width = as_int(read_register(reg::kWidth));
  s.region.height = as_int(read_register(reg::kHeight));
  s.region.reverse_x = read_register(reg::kReverseX) != 0;
  s.region.reverse_y = read_register(reg::kReverseY) != 0;
  s.pixel_format = read_register(reg::kPixelFormat);
  s.exposure_us = read_register(reg::kExposureUs);
  s.gain_centi_db = read_register(reg::kGainCentiDb);
  s.noise = options_.noise;
  s.noise_seed = options_.seed;
  s.imperfections.polariser_offsets_deg = options_.polariser_offsets_deg;
  s.imperfections.crosstalk = options_.crosstalk;
  return s;
}

void FakeCamera::apply_lost_ratio(double ratio) {
  if (ratio == applied_lost_ratio_)
    return;
  std::lock_guard lock(property_mutex_);
  if (stopping_)
    return;
  g_object_set(gv_camera_, "gvsp-lost-ratio", ratio, nullptr);
  applied_lost_ratio_ = ratio;
}

// The index the frame after this one will get (for rendering it ahead).
std::uint64_t FakeCamera::index_after(std::uint64_t produced, std::uint64_t next_index) const {
  if (options_.frame_id_jump_after && !jumped_ && produced == *options_.frame_id_jump_after)
    return next_index + options_.frame_id_jump_size;
  return next_index;
}

void FakeCamera::fill_pattern_callback(ArvBuffer *buffer, void *self, unsigned, unsigned, unsigned) {
  static_cast<FakeCamera *>(self)->fill(buffer);
}

std::string FakeCamera::describe_clock() const {
  std::string text;
  if (options_.clock_drift_ppm || options_.clock_offset_s)
    text = clock_.describe_free_running(); // before any PtpEnable: the start-up relation
  const FakeCameraOptions defaults;
  const bool ptp_options = options_.ptp_master || options_.ptp_fault_after_s || options_.ptp_lock_s != defaults.ptp_lock_s ||
                           options_.ptp_offset_ns != 0 || options_.ptp_jitter_ns != 0;
  if (ptp_options)
    text += (text.empty() ? "" : "\n") + clock_.describe_ptp();
  return text;
}

void FakeCamera::fill(ArvBuffer *buffer) {
  const auto now = std::chrono::steady_clock::now();
  // A triggered frame (TriggerMode On) or a free-running one; a stalled or lost frame
  // still takes its trigger.
  const std::optional<std::int64_t> triggered =
      triggers_ ? triggers_->take_fired(read_register(reg::kTriggerMode) == 1) : std::nullopt;
  const std::uint64_t produced = frames_produced_.load(std::memory_order_relaxed);

  // Frame-id jump: this frame takes an index (and so an id) further on, once.
  if (options_.frame_id_jump_after && !jumped_ && produced == *options_.frame_id_jump_after) {
    next_index_ += options_.frame_id_jump_size;
    jumped_ = true;
  }
  const std::uint64_t index = next_index_++;
  arv_buffer_set_frame_id(buffer, frame_id_for_index(index));
  write_register(reg::kFrameIndexHigh, std::uint32_t(index >> 32));
  write_register(reg::kFrameIndexLow, std::uint32_t(index));
  last_index_.store(index);
  frames_produced_.store(produced + 1);

  // The screen: frame `index` was asked for (and maybe rendered) already, later ones not
  // yet (the prefetch below asks for next_index_ or, after a jump, a later one), so a new
  // screen state shows from next_index_ on and every frame shows its index's state.
  if (screen_)
    if (Status st = screen_->poll(next_index_); !st)
      std::fprintf(stderr, "polar-fake-camera: lcd screen: %s\n", st.message().c_str());

  // Temperature follows the time spent streaming (gaps longer than a second are idle).
  if (last_fill_ != std::chrono::steady_clock::time_point{})
    streaming_seconds_ += std::min(1.0, std::chrono::duration<double>(now - last_fill_).count());
  last_fill_ = now;
  const double temperature = kIdleTemperatureC + kWarmUpC * (1.0 - std::exp(-streaming_seconds_ / kWarmUpTimeConstantS));
  write_register(reg::kTemperatureMilliC, std::uint32_t(std::int32_t(std::lround(temperature * 1000))));

  // Stall: from frame `stall_after` on, send nothing for stall_seconds. The frames are
  // still produced (their indices used up), only their packets are all dropped.
  bool stalled = false;
  if (options_.stall_after && produced >= *options_.stall_after) {
    if (!stall_started_) {
      stall_started_ = true;
      stall_end_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(options_.stall_seconds));
      std::fprintf(stderr, "polar-fake-camera: stalling for %g s after %llu frames\n", options_.stall_seconds,
                   static_cast<unsigned long long>(produced));
    }
    stalled = now < stall_end_;
  }
  if (stalled) {
    apply_lost_ratio(1.0);
    return;
  }

  const CaptureSettings settings = read_settings();
  std::optional<std::uint64_t> recorded;
  if (replay_) {
    recorded = replay_->recorded_frame(index);
    if (!recorded) { // --replay-once, and a client started acquisition again after the end
      apply_lost_ratio(1.0);
      end_replay();
      return;
    }
  }
  Status st = replay_ ? check_replay_settings(settings) : Status();
  if (st)
    st = replay_ ? replay_->take(*recorded, frame_bytes_) : renderer_.take(index, settings, frame_bytes_);
  apply_lost_ratio(options_.lost_ratio);

  // ArvGvFakeCamera only calls us when its buffer holds the payload of the current
  // registers, and sends exactly that many bytes.
  const auto &r = settings.region;
  const bool size_known = r.width > 0 && r.height > 0 && r.width <= sensor_width_ && r.height <= sensor_height_;
  const std::size_t payload = size_known ? aravis_payload_bytes(r.width, r.height, settings.pixel_format) : 0;
  // arv_buffer_get_data() hands out a const view; a fill pattern is where the data is made.
  auto *data = static_cast<std::uint8_t *>(const_cast<void *>(arv_buffer_get_data(buffer, nullptr)));
  if (st) {
    const std::size_t n = std::min(payload, frame_bytes_.size());
    std::memcpy(data, frame_bytes_.data(), n);
    std::memset(data + n, 0, payload - n);
    frames_sent_.fetch_add(1);
    last_error_.clear();
    if (screen_) {
      Status ack = screen_->frame_sent(index, frame_id_for_index(index));
      if (!ack && ack.message() != last_screen_error_)
        std::fprintf(stderr, "polar-fake-camera: lcd screen: %s\n", ack.message().c_str());
      last_screen_error_ = ack.message();
    }
  } else {
    std::memset(data, 0, payload);
    frames_failed_.fetch_add(1);
    if (st.message() != last_error_) { // once per distinct problem, not per frame
      std::fprintf(stderr, "polar-fake-camera: sending a black frame: %s\n", st.message().c_str());
      last_error_ = st.message();
    }
  }

  // A triggered frame: the device clock at its exposure start. Otherwise the device clock
  // (clock options, PTP) read once the frame is made, right before ArvGvFakeCamera sends
  // it (Aravis stamped the host's clock before rendering), so that its time to the
  // receiver varies as little as a camera's readout would; without clock options and PTP,
  // Aravis' own stamp stays.
  if (triggered)
    arv_buffer_set_timestamp(buffer, guint64(std::max<std::int64_t>(0, clock_.frame_device_ns(*triggered))));
  else if (!clock_.aravis_timestamps())
    arv_buffer_set_timestamp(buffer, guint64(std::max<std::int64_t>(0, clock_.frame_device_ns(host_realtime_ns()))));

  if (!replay_)
    renderer_.prefetch(index_after(produced + 1, next_index_), settings);
  else if (!replay_->loops() && *recorded + 1 == replay_->info().frames)
    end_replay(); // this last frame still goes out: ArvGvFakeCamera sends what we filled
}

Status FakeCamera::check_replay_settings(const CaptureSettings &s) const {
  const ReplayInfo &info = replay_->info();
  const auto differs = [&](const char *feature, std::int64_t value, std::int64_t recorded) {
    return Status::error("replay of '" + info.path + "': " + feature + " is " + std::to_string(value) +
                         ", the recording's is " + std::to_string(recorded) + " (" + std::to_string(info.width) + "x" +
                         std::to_string(info.height) + " " + info.pixel_format + ", phase " + info.phase.name() +
                         "); a replayed camera serves the recorded window and format only");
  };
  if (s.region.width != info.width)
    return differs("Width", s.region.width, info.width);
  if (s.region.height != info.height)
    return differs("Height", s.region.height, info.height);
  if (s.region.offset_x != info.phase.dx)
    return differs("OffsetX", s.region.offset_x, info.phase.dx);
  if (s.region.offset_y != info.phase.dy)
    return differs("OffsetY", s.region.offset_y, info.phase.dy);
  if (s.region.reverse_x || s.region.reverse_y)
    return differs(s.region.reverse_x ? "ReverseX" : "ReverseY", 1, 0);
  if (s.pixel_format != info.pixel_format_code) {
    const auto name = pixel_format_name(s.pixel_format);
    return Status::error("replay of '" + info.path + "': PixelFormat is " +
                         (name ? std::string(*name) : "code " + std::to_string(s.pixel_format)) +
                         ", the recording's is " + info.pixel_format +
                         "; a replayed camera serves the recorded window and format only");
  }
  return {};
}

void FakeCamera::end_replay() {
  // Acquisition off: ArvGvFakeCamera stops calling us until a client starts it again.
  write_register(reg::kAcquisition, 0);
  if (!replay_ended_.exchange(true)) {
    std::printf("polar-fake-camera: replay of %s ended after %llu frames; sending no more frames\n",
                replay_->info().path.c_str(), static_cast<unsigned long long>(replay_->info().frames));
    std::fflush(stdout);
  }
}

} // namespace polar::fake_camera
