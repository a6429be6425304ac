#include "config/daemon_config.h"

#include <algorithm>
#include <arpa/inet.h>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <glib.h>
#include <map>
#include <netinet/in.h>
#include <memory>
#include <set>
#include <sstream>

#include "core/input_file.h"
#include "core/pixel_format.h"
#include "demosaic/demosaic_factory.h"
#include "recording/recording_file.h"

namespace polar {
namespace {

struct KeyFileFree {
  void operator()(GKeyFile *k) const { g_key_file_free(k); }
};
struct GFreeStrv {
  void operator()(gchar **v) const { g_strfreev(v); }
};
using KeyFilePtr = std::unique_ptr<GKeyFile, KeyFileFree>;
using StrvPtr = std::unique_ptr<gchar *, GFreeStrv>;

// Every accepted key, by group; anything else in a file is an error.
const std::map<std::string, std::set<std::string>> &schema() {
  static const std::map<std::string, std::set<std::string>> s = {
      {"camera",
       {"serial", "pixel_format", "exposure_us", "gain_db", "frame_rate", "width", "height", "offset_x", "offset_y",
        "reverse_x", "reverse_y", "packet_size", "buffers", "lost_after_s", "reconnect_max_backoff_s", "trigger",
        "trigger_source", "trigger_activation", "trigger_delay_us", "ptp", "ptp_timescale"}},
      {"demosaic", {"method", "model", "threads", "tile", "precision", "queue_depth", "drop_policy", "overload"}},
      {"publish", {"endpoint", "planes", "dtype", "send_hwm", "preview_downscale"}},
      {"control", {"endpoint", "max_request_bytes"}},
      {"log", {"level"}},
      {"security", {"server_secret_key", "authorized_keys", "allow_insecure_remote"}},
      {"record", {"directory", "queue_frames", "compression"}},
      {"confidence",
       {"full_well_electrons", "read_noise_electrons", "saturation", "s0_floor", "dolp_floor", "unpolarised_sigmas"}},
      {"http",
       {"endpoint", "tls_certificate", "tls_key", "token_file", "max_viewers", "view_fps", "view_downscale",
        "jpeg_quality", "stall_timeout_s"}},
  };
  return s;
}

std::string join(const std::set<std::string> &items) {
  std::string out;
  for (const auto &i : items)
    out += (out.empty() ? "" : ", ") + i;
  return out;
}

std::string join(const std::vector<std::string> &items) {
  std::string out;
  for (const auto &i : items)
    out += (out.empty() ? "" : ", ") + i;
  return out;
}

std::string trim(const std::string &s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos)
    return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

class Reader {
public:
  Reader(GKeyFile *file, std::string source) : file_(file), source_(std::move(source)) {}

  std::optional<std::string> raw(const char *group, const char *key) {
    if (!g_key_file_has_key(file_, group, key, nullptr))
      return std::nullopt;
    gchar *v = g_key_file_get_value(file_, group, key, nullptr);
    std::string out = v ? trim(v) : "";
    g_free(v);
    return out;
  }

  void fail(const char *group, const char *key, const std::string &value, const std::string &accepted) {
    if (error_.empty())
      error_ = source_ + ": [" + group + "] " + key + " = '" + value + "' is invalid: expected " + accepted +
               accepted_suffix_;
  }

  // A [camera] setting polard writes at every open: reads it with `read`, unless its value
  // is `leave`, which keeps the camera's own (true is returned). A bad value's message
  // offers `leave` too.
  template <typename Read> bool unless_leave(const char *key, Read read) {
    if (raw("camera", key) == std::optional<std::string>(kLeaveCameraSetting))
      return true;
    accepted_suffix_ = std::string(", or ") + kLeaveCameraSetting + " (the camera's own setting)";
    read();
    accepted_suffix_.clear();
    return false;
  }

  void string(const char *group, const char *key, std::string &out, bool required = false) {
    auto v = raw(group, key);
    if (!v) {
      if (required && error_.empty())
        error_ = source_ + ": [" + group + "] " + key + " is required";
      return;
    }
    if (v->empty() && required)
      return fail(group, key, *v, "a non-empty value");
    out = *v;
  }

  template <typename T> void integer(const char *group, const char *key, T &out, long min, long max) {
    auto v = raw(group, key);
    if (!v)
      return;
    // Decimal digits with an optional '-', nothing else: no '+', no hex prefix, no
    // trailing characters (std::from_chars, which is also locale-independent).
    long n = 0;
    const char *first = v->data(), *last = v->data() + v->size();
    const auto [ptr, ec] = std::from_chars(first, last, n, 10);
    if (v->empty() || ec != std::errc() || ptr != last || n < min || n > max)
      return fail(group, key, *v,
                  "a decimal integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    out = T(n);
  }

  template <typename T> void real(const char *group, const char *key, T &out, double min, double max) {
    auto v = raw(group, key);
    if (!v)
      return;
    // A decimal number (12, 0.5, 1e4) and nothing after it: std::from_chars refuses the
    // hex floats ("0x10") that strtod takes, a '+' sign, and is locale-independent.
    double n = 0.0;
    const char *first = v->data(), *last = v->data() + v->size();
    const auto [ptr, ec] = std::from_chars(first, last, n, std::chars_format::general);
    if (v->empty() || ec != std::errc() || ptr != last || !std::isfinite(n) || n < min || n > max) {
      std::ostringstream range;
      range << "a decimal number in [" << min << ", " << max << "]";
      return fail(group, key, *v, range.str());
    }
    out = n;
  }

  template <typename T> void boolean(const char *group, const char *key, T &out) {
    auto v = raw(group, key);
    if (!v)
      return;
    if (*v == "true" || *v == "yes" || *v == "1")
      out = true;
    else if (*v == "false" || *v == "no" || *v == "0")
      out = false;
    else
      fail(group, key, *v, "true or false");
  }

  template <typename E>
  void choice(const char *group, const char *key, E &out, const std::vector<std::pair<std::string, E>> &options) {
    auto v = raw(group, key);
    if (!v)
      return;
    std::vector<std::string> names;
    for (const auto &[name, value] : options) {
      if (*v == name) {
        out = value;
        return;
      }
      names.push_back(name);
    }
    fail(group, key, *v, "one of " + join(names));
  }

  std::optional<std::vector<std::string>> list(const char *group, const char *key) {
    auto v = raw(group, key);
    if (!v)
      return std::nullopt;
    std::vector<std::string> items;
    std::stringstream ss(*v);
    for (std::string item; std::getline(ss, item, ',');)
      if (auto t = trim(item); !t.empty())
        items.push_back(t);
    return items;
  }

  const std::string &error() const { return error_; }
  void set_error(std::string e) {
    if (error_.empty())
      error_ = std::move(e);
  }
  const std::string &source() const { return source_; }

private:
  GKeyFile *file_;
  std::string source_;
  std::string error_;
  std::string accepted_suffix_; // appended to what fail() says is accepted
};

// The syntax of an endpoint polard binds (what ZeroMQ's bind accepts, stricter where
// libzmq is lax: it reads the port with atoi, so "5abc" binds 5 and "70000" binds 4464).
// Whether a host exists here, an ipc directory exists, a port is free is for
// check_daemon_environment() (config/config_checks.h). Empty when valid, else what is wrong.
std::string endpoint_syntax_error(const std::string &e) {
  if (e.rfind("tcp://", 0) == 0) {
    const std::string address = e.substr(6);
    const auto colon = address.rfind(':');
    if (colon == std::string::npos)
      return "no port: expected tcp://HOST:PORT";
    const std::string host = address.substr(0, colon), port = address.substr(colon + 1);
    if (host.empty())
      return "no host: expected tcp://HOST:PORT with HOST '*', an IPv4 address or an interface name";
    if (host.front() == '[' || host.find(':') != std::string::npos)
      return "IPv6 addresses are not supported (polard binds IPv4): use '*', an IPv4 address or an interface name";
    if (host.find(';') != std::string::npos)
      return "a source address (';') is for connecting, not binding";
    if (port != "*") {
      unsigned n = 0;
      const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), n, 10);
      if (port.empty() || ec != std::errc() || ptr != port.data() + port.size() || n > 65535)
        return "port '" + port + "' is not a decimal number in [0, 65535] or '*'";
    }
    return "";
  }
  if (e.rfind("ipc://", 0) == 0) {
    const std::string path = e.substr(6);
    if (path.empty())
      return "no path: expected ipc://PATH, ipc://@NAME or ipc://*";
    return "";
  }
  if (e.rfind("inproc://", 0) == 0)
    return e.size() > 9 ? "" : "no name: expected inproc://NAME";
  return "not a ZeroMQ endpoint polard can bind (tcp://, ipc://, inproc://)";
}

// The syntax of [http] endpoint, "HOST:PORT": HOST an IPv4 address, a host name or a
// bracketed IPv6 address ("[::1]"), PORT decimal in [0, 65535] (0: an ephemeral port).
// Whether HOST resolves to an address of this machine is check_daemon_environment()'s.
// Empty when valid, else what is wrong.
std::string http_endpoint_syntax_error(const std::string &e) {
  if (e.find("://") != std::string::npos)
    return "no scheme: HOST:PORT only (TLS is [http] tls_certificate's)";
  const auto colon = e.rfind(':');
  if (colon == std::string::npos)
    return "no port";
  const std::string host = e.substr(0, colon), port = e.substr(colon + 1);
  if (host.empty())
    return "no host (0.0.0.0 for every IPv4 address)";
  const bool bracketed = host.size() > 2 && host.front() == '[' && host.back() == ']';
  if (!bracketed && host.find(':') != std::string::npos)
    return "an IPv6 address goes in brackets: [::1]:8080";
  const std::string name = bracketed ? host.substr(1, host.size() - 2) : host;
  if (!std::all_of(name.begin(), name.end(), [&](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-' || (bracketed && ch == ':');
      }))
    return "host '" + host + "' is not an address or a host name";
  unsigned n = 0;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), n, 10);
  if (port.empty() || ec != std::errc() || ptr != port.data() + port.size() || n > 65535)
    return "port '" + port + "' is not a decimal number in [0, 65535]";
  return "";
}

// The text before GLib reads it: NUL bytes (GLib's strings end at the first, so a NUL in a
// value cuts it short) and duplicate groups and keys (GLib silently merges groups and keeps
// a key's last value). Lines are read as GLib reads them: leading blanks skipped, '#'
// comments, "[group]" headers, "key = value" (a key ends before '=', trailing blanks cut).
Status check_text(const std::string &text, const std::string &source) {
  std::map<std::string, int> group_line;
  std::map<std::pair<std::string, std::string>, int> key_line;
  std::string group;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const std::string where = source + ": line " + std::to_string(line_no);
    std::string key;
    const std::string stripped = line.substr(std::min(line.find_first_not_of(" \t"), line.size()));
    const bool header = !stripped.empty() && stripped.front() == '[';
    if (!header && !stripped.empty() && stripped.front() != '#') {
      const auto eq = stripped.find('=');
      key = trim(stripped.substr(0, eq == std::string::npos ? stripped.size() : eq));
    }
    if (line.find('\0') != std::string::npos) {
      std::string what = "a NUL byte";
      if (!key.empty() && key.find('\0') == std::string::npos)
        what += " in the value of [" + group + "] " + key;
      else if (!group.empty())
        what += " in [" + group + "]";
      return Status::error(where + ": " + what + "; a config file is text without NUL bytes");
    }
    if (header) {
      const auto close = stripped.find(']');
      if (close == std::string::npos)
        continue; // GLib reports it
      group = stripped.substr(1, close - 1);
      if (auto [it, fresh] = group_line.emplace(group, line_no); !fresh)
        return Status::error(where + ": duplicate group [" + group + "] (first at line " + std::to_string(it->second) +
                             "); each group at most once");
    } else if (!key.empty()) {
      if (auto [it, fresh] = key_line.emplace(std::make_pair(group, key), line_no); !fresh)
        return Status::error(where + ": duplicate key '" + key + "' in [" + group + "] (first at line " +
                             std::to_string(it->second) + "); each key at most once");
    }
  }
  return {};
}

Status check_unknown(GKeyFile *file, const std::string &source) {
  gsize ngroups = 0;
  StrvPtr groups(g_key_file_get_groups(file, &ngroups));
  std::set<std::string> group_names;
  for (const auto &[g, keys] : schema())
    group_names.insert(g);
  for (gsize i = 0; i < ngroups; ++i) {
    const std::string group = groups.get()[i];
    auto it = schema().find(group);
    if (it == schema().end())
      return Status::error(source + ": unknown group [" + group + "]; accepted groups: " + join(group_names));
    gsize nkeys = 0;
    StrvPtr keys(g_key_file_get_keys(file, group.c_str(), &nkeys, nullptr));
    for (gsize k = 0; k < nkeys; ++k)
      if (!it->second.count(keys.get()[k]))
        return Status::error(source + ": unknown key '" + keys.get()[k] + "' in [" + group +
                             "]; accepted keys: " + join(it->second));
  }
  return {};
}

// The tcp host of an endpoint ("tcp://HOST:PORT"), brackets kept; nullopt when it is not tcp.
std::optional<std::string_view> tcp_host(std::string_view endpoint) {
  constexpr std::string_view scheme = "tcp://";
  if (endpoint.substr(0, scheme.size()) != scheme)
    return std::nullopt;
  std::string_view address = endpoint.substr(scheme.size());
  const auto colon = address.rfind(':');
  return colon == std::string_view::npos ? address : address.substr(0, colon);
}

// A numeric IPv4 address in 127.0.0.0/8, read as ZeroMQ reads a bind address (getaddrinfo
// with AI_NUMERICHOST, that is inet_aton: "127.1" is 127.0.0.1).
bool ipv4_loopback(std::string_view host) {
  in_addr address{};
  return ::inet_aton(std::string(host).c_str(), &address) != 0 && (ntohl(address.s_addr) >> 24) == 127;
}

} // namespace

bool http_endpoint_is_loopback(std::string_view endpoint) {
  // The same hosts as for ZeroMQ, but not "lo": an HTTP host is an address or a name.
  const auto colon = endpoint.rfind(':');
  const std::string_view host = colon == std::string_view::npos ? endpoint : endpoint.substr(0, colon);
  return !endpoint.empty() && host != "lo" && endpoint_is_loopback("tcp://" + std::string(endpoint));
}

bool http_secured(const HttpConfig &http) { return !http.tls_certificate.empty() && !http.token_file.empty(); }

bool endpoint_is_loopback(std::string_view endpoint) {
  if (endpoint.substr(0, 6) == "ipc://" || endpoint.substr(0, 9) == "inproc://")
    return true;
  const auto host = tcp_host(endpoint);
  if (!host)
    return false;
  // "lo" is the loopback interface's name: ZeroMQ binds its address, 127.0.0.1.
  return *host == "localhost" || *host == "lo" || *host == "::1" || *host == "[::1]" || ipv4_loopback(*host);
}

std::optional<std::pair<std::string, std::string>> first_remote_endpoint(const DaemonConfig &config) {
  for (const auto &e : config.publish.endpoints)
    if (!endpoint_is_loopback(e))
      return std::make_pair(std::string("publish"), e);
  if (!endpoint_is_loopback(config.control.endpoint))
    return std::make_pair(std::string("control"), config.control.endpoint);
  if (config.http.enabled() && !http_endpoint_is_loopback(config.http.endpoint))
    return std::make_pair(std::string("http"), config.http.endpoint);
  return std::nullopt;
}

std::optional<std::pair<std::string, std::string>> first_unprotected_endpoint(const DaemonConfig &config) {
  if (!config.security.curve()) {
    for (const auto &e : config.publish.endpoints)
      if (!endpoint_is_loopback(e))
        return std::make_pair(std::string("publish"), e);
    if (!endpoint_is_loopback(config.control.endpoint))
      return std::make_pair(std::string("control"), config.control.endpoint);
  }
  // CURVE does not cover HTTP: its own TLS and token do.
  if (config.http.enabled() && !http_endpoint_is_loopback(config.http.endpoint) && !http_secured(config.http))
    return std::make_pair(std::string("http"), config.http.endpoint);
  return std::nullopt;
}

bool DaemonConfig::wants_plane(std::string_view name) const {
  return std::find(publish.planes.begin(), publish.planes.end(), name) != publish.planes.end();
}

bool insecure_remote(const DaemonConfig &config) {
  return config.security.allow_insecure_remote && first_unprotected_endpoint(config).has_value();
}

const std::vector<std::string> &known_plane_names() {
  static const std::vector<std::string> names = {"intensity", "aolp", "dolp", "s1", "s2", "raw", "validity", "aolp_sigma"};
  return names;
}

bool valid_serial(const std::string &serial) {
  return !serial.empty() && serial.size() <= 64 && serial.front() != '.' &&
         std::all_of(serial.begin(), serial.end(), [](char ch) {
           return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' ||
                  ch == '_' || ch == '.';
         });
}

const char *serial_rule() {
  return "1-64 characters of ASCII letters, digits, '-', '_' or '.', not starting with '.'";
}

namespace {

// [camera] trigger and the keys that only mean something with it: a line or an edge given
// for another mode is an error rather than silently ignored.
void read_trigger(Reader &r, TriggerConfig &t) {
  r.choice<TriggerMode>("camera", "trigger", t.mode,
                        {{"free", TriggerMode::Free}, {"software", TriggerMode::Software},
                         {"hardware", TriggerMode::Hardware}});
  const auto need = [&](const char *key, bool ok, const char *modes) {
    if (!ok && r.raw("camera", key))
      r.set_error(r.source() + ": [camera] " + key + " applies to trigger = " + modes + " only; trigger is " +
                  trigger_mode_name(t.mode));
  };
  need("trigger_source", t.mode == TriggerMode::Hardware, "hardware");
  need("trigger_activation", t.mode == TriggerMode::Hardware, "hardware");
  need("trigger_delay_us", t.mode != TriggerMode::Free, "software or hardware");
  r.choice<std::string>("camera", "trigger_source", t.line,
                        {{"Line0", "Line0"}, {"Line1", "Line1"}, {"Line2", "Line2"}, {"Line3", "Line3"}});
  // Whether the camera has the edge is checked when it is opened (its TriggerActivation entries).
  r.choice<std::string>("camera", "trigger_activation", t.activation,
                        {{"RisingEdge", "RisingEdge"}, {"FallingEdge", "FallingEdge"}, {"AnyEdge", "AnyEdge"},
                         {"LevelHigh", "LevelHigh"}, {"LevelLow", "LevelLow"}});
  t.delay_given = r.raw("camera", "trigger_delay_us").has_value();
  r.real("camera", "trigger_delay_us", t.delay_us, 0.0, 10e6);
}

} // namespace

Result<DaemonConfig> parse_daemon_config(const std::string &text, const std::string &source) {
  if (auto s = check_text(text, source); !s.ok())
    return s;
  KeyFilePtr file(g_key_file_new());
  GError *gerror = nullptr;
  if (!g_key_file_load_from_data(file.get(), text.data(), text.size(), G_KEY_FILE_NONE, &gerror)) {
    std::string message = source + ": not a valid key-file: " + (gerror ? gerror->message : "unknown error");
    g_clear_error(&gerror);
    return Status::error(message);
  }
  if (auto s = check_unknown(file.get(), source); !s.ok())
    return s;

  DaemonConfig c;
  c.source = source;
  Reader r(file.get(), source);

  auto &cam = c.camera;
  r.string("camera", "serial", cam.serial, true);
  if (!cam.serial.empty() && !valid_serial(cam.serial))
    r.fail("camera", "serial", cam.serial, serial_rule());
  // The settings written at every open; `leave` (like no key, except for ReverseX/Y, which
  // default to false) keeps the camera's own value.
  r.unless_leave("pixel_format", [&] {
    if (auto pf = r.raw("camera", "pixel_format")) {
      if (auto found = find_pixel_format(*pf); found.ok())
        cam.pixel_format = *pf;
      else
        r.set_error(source + ": [camera] pixel_format: " + found.message() + ", or " + kLeaveCameraSetting +
                    " (the camera's own setting)");
    }
  });
  r.unless_leave("exposure_us", [&] { r.real("camera", "exposure_us", cam.exposure_us, 1.0, 1e8); });
  r.unless_leave("gain_db", [&] { r.real("camera", "gain_db", cam.gain_db, -20.0, 60.0); });
  r.unless_leave("frame_rate", [&] { r.real("camera", "frame_rate", cam.frame_rate, 0.01, 1000.0); });
  r.unless_leave("width", [&] { r.integer("camera", "width", cam.width, 2, 65536); });
  r.unless_leave("height", [&] { r.integer("camera", "height", cam.height, 2, 65536); });
  r.unless_leave("offset_x", [&] { r.integer("camera", "offset_x", cam.offset_x, 0, 65536); });
  r.unless_leave("offset_y", [&] { r.integer("camera", "offset_y", cam.offset_y, 0, 65536); });
  if (r.unless_leave("reverse_x", [&] { r.boolean("camera", "reverse_x", cam.reverse_x); }))
    cam.reverse_x.reset();
  if (r.unless_leave("reverse_y", [&] { r.boolean("camera", "reverse_y", cam.reverse_y); }))
    cam.reverse_y.reset();
  r.integer("camera", "packet_size", cam.packet_size, 0, 65535);
  if (cam.packet_size != 0 && cam.packet_size < 576)
    r.fail("camera", "packet_size", std::to_string(cam.packet_size), "0 (negotiate) or 576..65535 bytes");
  r.integer("camera", "buffers", cam.buffers, 2, 256);
  r.real("camera", "lost_after_s", cam.lost_after_s, 0.1, 3600.0);
  r.real("camera", "reconnect_max_backoff_s", cam.reconnect_max_backoff_s, 0.1, 3600.0);
  read_trigger(r, cam.trigger);
  r.choice<std::optional<bool>>("camera", "ptp", cam.ptp.enable,
                                {{"on", true}, {"off", false}, {kLeaveCameraSetting, std::nullopt}});
  r.choice<bool>("camera", "ptp_timescale", cam.ptp.tai, {{"tai", true}, {"utc", false}});
  if (cam.width && *cam.width % 2)
    r.fail("camera", "width", std::to_string(*cam.width), "an even number (whole 2x2 polarizer cells)");
  if (cam.height && *cam.height % 2)
    r.fail("camera", "height", std::to_string(*cam.height), "an even number (whole 2x2 polarizer cells)");

  auto &dem = c.demosaic;
  r.string("demosaic", "method", dem.method);
  {
    const std::vector<std::string> methods = demosaic_methods();
    if (std::find(methods.begin(), methods.end(), dem.method) == methods.end())
      r.fail("demosaic", "method", dem.method, "one of " + join(methods));
  }
  r.string("demosaic", "model", dem.model);
  r.integer("demosaic", "threads", dem.threads, 0, 256);
  r.integer("demosaic", "tile", dem.tile, 32, 1024);
  if (dem.tile % 4)
    r.fail("demosaic", "tile", std::to_string(dem.tile), "a multiple of 4 in [32, 1024]");
  if (auto v = r.raw("demosaic", "precision")) {
    if (auto p = kernels::parse_precision(*v))
      dem.precision = *p;
    else if (*v == "int8")
      r.fail("demosaic", "precision", *v,
             "one of " + std::string(kernels::precision_names()) + " (int8 is not available in this build)");
    else
      r.fail("demosaic", "precision", *v, "one of " + std::string(kernels::precision_names()));
  }
  r.integer("demosaic", "queue_depth", c.queue.depth, 1, 64);
  r.choice<DropPolicy>("demosaic", "drop_policy", c.queue.drop_policy,
                       {{"oldest", DropPolicy::DropOldest}, {"newest", DropPolicy::DropNewest}});
  r.choice<OverloadPolicy>("demosaic", "overload", c.queue.overload,
                           {{"latest", OverloadPolicy::Latest}, {"queue", OverloadPolicy::Queue}});

  auto &pub = c.publish;
  if (auto endpoints = r.list("publish", "endpoint")) {
    if (endpoints->empty())
      r.fail("publish", "endpoint", "", "one or more ZeroMQ endpoints, e.g. tcp://127.0.0.1:5555");
    for (const auto &e : *endpoints)
      if (const std::string why = endpoint_syntax_error(e); !why.empty())
        r.fail("publish", "endpoint", e,
               "a ZeroMQ endpoint such as tcp://127.0.0.1:5555 or ipc:///run/polard/x (" + why + ")");
    pub.endpoints = *endpoints;
  }
  if (auto planes = r.list("publish", "planes")) {
    if (planes->empty())
      r.fail("publish", "planes", "", "a comma-separated subset of " + join(known_plane_names()));
    std::set<std::string> seen;
    for (const auto &p : *planes) {
      if (std::find(known_plane_names().begin(), known_plane_names().end(), p) == known_plane_names().end())
        r.fail("publish", "planes", p, "a comma-separated subset of " + join(known_plane_names()));
      if (!seen.insert(p).second)
        r.fail("publish", "planes", p, "each plane at most once");
    }
    pub.planes = *planes;
  }
  r.choice<PlaneDtype>("publish", "dtype", pub.dtype,
                       {{"f32", PlaneDtype::F32}, {"u16", PlaneDtype::U16}, {"u8", PlaneDtype::U8}});
  r.integer("publish", "send_hwm", pub.send_hwm, 1, 1000);
  r.integer("publish", "preview_downscale", pub.preview_downscale, 0, 8);
  if (pub.preview_downscale != 0 && pub.preview_downscale != 2 && pub.preview_downscale != 4 &&
      pub.preview_downscale != 8)
    r.fail("publish", "preview_downscale", std::to_string(pub.preview_downscale), "0 (off), 2, 4 or 8");

  r.string("control", "endpoint", c.control.endpoint);
  if (const std::string why = endpoint_syntax_error(c.control.endpoint); !why.empty())
    r.fail("control", "endpoint", c.control.endpoint,
           "a ZeroMQ endpoint such as tcp://127.0.0.1:5556 (" + why + ")");
  for (const auto &e : pub.endpoints)
    if (e == c.control.endpoint && e.find('*') == std::string::npos) // two wildcards bind two ports
      r.fail("control", "endpoint", e, "an endpoint different from [publish] endpoint");
  r.integer("control", "max_request_bytes", c.control.max_request_bytes, 256, 1 << 20);

  r.choice<std::string>("log", "level", c.log_level,
                        {{"debug", "debug"}, {"info", "info"}, {"warning", "warning"}, {"error", "error"}});

  // [security]: the files themselves are read by the security layer (load_security), at
  // start, by --check-config and on reload; here only what the text alone can tell.
  auto &sec = c.security;
  r.string("security", "server_secret_key", sec.server_secret_key, false);
  r.string("security", "authorized_keys", sec.authorized_keys, false);
  r.boolean("security", "allow_insecure_remote", sec.allow_insecure_remote);
  if (sec.server_secret_key.empty() != sec.authorized_keys.empty())
    r.set_error(source + ": [security] " +
                (sec.server_secret_key.empty() ? "authorized_keys is set without server_secret_key"
                                               : "server_secret_key is set without authorized_keys") +
                ": set both [security] server_secret_key (the server's .key_secret file) and "
                "[security] authorized_keys (the client keys it accepts) to turn CURVE on, or neither");

  // [confidence]: the noise model and thresholds of the validity and aolp_sigma planes
  // (demosaic/confidence_planes.h), used when [publish] planes lists either.
  auto &conf = c.confidence;
  r.real("confidence", "full_well_electrons", conf.sensor.full_well_electrons, 1.0, 1e9);
  r.real("confidence", "read_noise_electrons", conf.sensor.read_noise_electrons, 0.0, 1e6);
  r.real("confidence", "saturation", conf.saturation, 0.001, 1.0);
  r.real("confidence", "s0_floor", conf.s0_floor, 0.0, 2.0);
  r.real("confidence", "dolp_floor", conf.dolp_floor, 0.0, 0.999);
  r.real("confidence", "unpolarised_sigmas", conf.unpolarised_sigmas, 0.0, 10.0);

  // [record]: where polard's recorder may write (the directory's existence and permissions
  // are check_daemon_environment's), how far its writer may lag, and the default filter.
  auto &rec = c.record;
  r.string("record", "directory", rec.directory);
  if (!rec.directory.empty() && (rec.directory.front() != '/' || rec.directory.size() > 4096))
    r.fail("record", "directory", rec.directory, "an absolute directory path (starting with '/'), at most 4096 bytes");
  r.integer("record", "queue_frames", rec.queue_frames, 1, 256);
  if (auto v = r.raw("record", "compression")) {
    if (auto parsed = recording::Compression::parse(*v); parsed.ok())
      rec.compression = parsed->name();
    else
      r.fail("record", "compression", *v, "one of none, deflate, deflate:N, shuffle-deflate, shuffle-deflate:N (N 1..9)");
  }

  // [http]: the text's part; the files, the host and the non-loopback rule are
  // check_daemon_environment()'s (config/config_checks.h).
  auto &http = c.http;
  r.string("http", "endpoint", http.endpoint);
  if (auto v = r.raw("http", "endpoint"); v && v->empty())
    r.fail("http", "endpoint", "", "HOST:PORT, e.g. 127.0.0.1:8080 (leave the key out for no HTTP server)");
  if (!http.endpoint.empty())
    if (const std::string why = http_endpoint_syntax_error(http.endpoint); !why.empty())
      r.fail("http", "endpoint", http.endpoint, "HOST:PORT such as 127.0.0.1:8080 (" + why + ")");
  r.string("http", "tls_certificate", http.tls_certificate);
  r.string("http", "tls_key", http.tls_key);
  r.string("http", "token_file", http.token_file);
  r.integer("http", "max_viewers", http.max_viewers, 1, 256);
  r.real("http", "view_fps", http.view_fps, 0.1, 60.0);
  r.integer("http", "view_downscale", http.view_downscale, 0, 8);
  if (http.view_downscale != 0 && http.view_downscale != 1 && http.view_downscale != 2 && http.view_downscale != 4 &&
      http.view_downscale != 8)
    r.fail("http", "view_downscale", std::to_string(http.view_downscale),
           "0 (the smallest giving a width <= 1280), 1, 2, 4 or 8");
  r.integer("http", "jpeg_quality", http.jpeg_quality, 10, 100);
  r.integer("http", "stall_timeout_s", http.stall_timeout_s, 1, 300);
  if (http.tls_certificate.empty() != http.tls_key.empty())
    r.set_error(source + ": [http] " +
                (http.tls_certificate.empty() ? "tls_key is set without tls_certificate"
                                              : "tls_certificate is set without tls_key") +
                ": set both (a PEM certificate and its private key) to serve HTTPS, or neither");
  for (const auto &[key, v] : {std::pair<const char *, const std::string *>{"tls_certificate", &http.tls_certificate},
                                {"tls_key", &http.tls_key},
                                {"token_file", &http.token_file}})
    if (!v->empty() && v->front() != '/')
      r.fail("http", key, *v, "an absolute file path (starting with '/')");
  if (http.endpoint.empty() && (!http.tls_certificate.empty() || !http.token_file.empty()))
    r.set_error(source + ": [http] tls_certificate, tls_key and token_file need [http] endpoint (HOST:PORT): "
                         "without it polard serves no HTTP");

  if (!r.error().empty())
    return Status::error(r.error());
  return c;
}

const char *trigger_mode_name(TriggerMode mode) {
  switch (mode) {
  case TriggerMode::Software: return "software";
  case TriggerMode::Hardware: return "hardware";
  case TriggerMode::Free: break;
  }
  return "free";
}

const char *overload_policy_name(OverloadPolicy policy) {
  return policy == OverloadPolicy::Latest ? "latest" : "queue";
}

Result<std::string> read_config_file(const std::string &path) {
  auto file = InputFile::open(path, "config file");
  if (!file.ok())
    return file.status();
  auto bytes = file->read_all(std::uint64_t(1) << 20);
  if (!bytes.ok())
    return bytes.status();
  return std::string(bytes->begin(), bytes->end());
}

Result<DaemonConfig> load_daemon_config(const std::string &path) {
  auto text = read_config_file(path);
  if (!text.ok())
    return text.status();
  return parse_daemon_config(*text, path);
}

Result<std::string> config_path_for_serial(const std::string &serial, const std::string &dir) {
  if (!valid_serial(serial))
    return Status::error("serial '" + serial + "' is not valid: expected " + serial_rule());
  return dir + "/" + serial + ".conf";
}

std::vector<ConfigEntry> config_entries(const DaemonConfig &c) {
  std::vector<ConfigEntry> out;
  auto add = [&](const char *section, const char *key, const std::string &value) {
    out.push_back({section, key, value});
  };
  auto num = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  auto flag = [](bool b) { return std::string(b ? "true" : "false"); };
  const auto &cam = c.camera;
  add("camera", "serial", cam.serial);
  if (cam.pixel_format) add("camera", "pixel_format", *cam.pixel_format);
  if (cam.exposure_us) add("camera", "exposure_us", num(*cam.exposure_us));
  if (cam.gain_db) add("camera", "gain_db", num(*cam.gain_db));
  if (cam.frame_rate) add("camera", "frame_rate", num(*cam.frame_rate));
  if (cam.width) add("camera", "width", std::to_string(*cam.width));
  if (cam.height) add("camera", "height", std::to_string(*cam.height));
  if (cam.offset_x) add("camera", "offset_x", std::to_string(*cam.offset_x));
  if (cam.offset_y) add("camera", "offset_y", std::to_string(*cam.offset_y));
  add("camera", "reverse_x", cam.reverse_x ? flag(*cam.reverse_x) : kLeaveCameraSetting);
  add("camera", "reverse_y", cam.reverse_y ? flag(*cam.reverse_y) : kLeaveCameraSetting);
  add("camera", "packet_size", std::to_string(cam.packet_size));
  add("camera", "buffers", std::to_string(cam.buffers));
  add("camera", "lost_after_s", num(cam.lost_after_s));
  add("camera", "reconnect_max_backoff_s", num(cam.reconnect_max_backoff_s));
  add("camera", "trigger", trigger_mode_name(cam.trigger.mode));
  if (cam.trigger.mode == TriggerMode::Hardware) {
    add("camera", "trigger_source", cam.trigger.line);
    add("camera", "trigger_activation", cam.trigger.activation);
  }
  add("camera", "ptp", !cam.ptp.enable ? kLeaveCameraSetting : *cam.ptp.enable ? "on" : "off");
  add("camera", "ptp_timescale", cam.ptp.tai ? "tai" : "utc");
  if (cam.trigger.mode != TriggerMode::Free && cam.trigger.delay_given)
    add("camera", "trigger_delay_us", num(cam.trigger.delay_us));
  const auto &d = c.demosaic;
  add("demosaic", "method", d.method);
  add("demosaic", "model", d.model);
  add("demosaic", "threads", std::to_string(d.threads));
  add("demosaic", "tile", std::to_string(d.tile));
  add("demosaic", "queue_depth", std::to_string(c.queue.depth));
  add("demosaic", "drop_policy", c.queue.drop_policy == DropPolicy::DropOldest ? "oldest" : "newest");
  add("demosaic", "overload", overload_policy_name(c.queue.overload));
  add("demosaic", "precision", std::string(kernels::precision_name(d.precision)));
  const auto &p = c.publish;
  add("publish", "endpoint", join(p.endpoints));
  add("publish", "planes", join(p.planes));
  add("publish", "dtype", p.dtype == PlaneDtype::F32 ? "f32" : p.dtype == PlaneDtype::U16 ? "u16" : "u8");
  add("publish", "send_hwm", std::to_string(p.send_hwm));
  add("publish", "preview_downscale", std::to_string(p.preview_downscale));
  const auto &conf = c.confidence;
  add("confidence", "full_well_electrons", num(conf.sensor.full_well_electrons));
  add("confidence", "read_noise_electrons", num(conf.sensor.read_noise_electrons));
  add("confidence", "saturation", num(conf.saturation));
  add("confidence", "s0_floor", num(conf.s0_floor));
  add("confidence", "dolp_floor", num(conf.dolp_floor));
  add("confidence", "unpolarised_sigmas", num(conf.unpolarised_sigmas));
  add("control", "endpoint", c.control.endpoint);
  add("control", "max_request_bytes", std::to_string(c.control.max_request_bytes));
  add("log", "level", c.log_level);
  if (c.security.curve()) {
    add("security", "server_secret_key", c.security.server_secret_key);
    add("security", "authorized_keys", c.security.authorized_keys);
  }
  add("security", "allow_insecure_remote", flag(c.security.allow_insecure_remote));
  if (!c.record.directory.empty())
    add("record", "directory", c.record.directory);
  add("record", "queue_frames", std::to_string(c.record.queue_frames));
  add("record", "compression", c.record.compression);
  const auto &h = c.http;
  if (h.enabled()) {
    add("http", "endpoint", h.endpoint);
    if (!h.tls_certificate.empty()) add("http", "tls_certificate", h.tls_certificate);
    if (!h.tls_key.empty()) add("http", "tls_key", h.tls_key);
    if (!h.token_file.empty()) add("http", "token_file", h.token_file);
    add("http", "max_viewers", std::to_string(h.max_viewers));
    add("http", "view_fps", num(h.view_fps));
    add("http", "view_downscale", std::to_string(h.view_downscale));
    add("http", "jpeg_quality", std::to_string(h.jpeg_quality));
    add("http", "stall_timeout_s", std::to_string(h.stall_timeout_s));
  }
  std::stable_sort(out.begin(), out.end(), [](const ConfigEntry &a, const ConfigEntry &b) {
    return a.section != b.section ? a.section < b.section : a.key < b.key;
  });
  return out;
}

} // namespace polar
