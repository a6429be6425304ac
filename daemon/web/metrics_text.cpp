#include "web/metrics_text.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

namespace polar::web {
namespace {

using Labels = std::vector<std::pair<std::string_view, std::string>>;

// A label value as the text format wants it: backslash, double quote and line feed escaped.
std::string escape_label(std::string_view v) {
  std::string out;
  out.reserve(v.size());
  for (char c : v) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string number(double v) {
  if (v != v)
    return "NaN";
  if (v == 1.0 / 0.0)
    return "+Inf";
  if (v == -1.0 / 0.0)
    return "-Inf";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v); // shortest text that reads back exactly
  return ec == std::errc() ? std::string(buf, end) : "NaN";
}

std::string number(std::uint64_t v) { return std::to_string(v); } // counters exactly, never via double

// The exposition, one family at a time: HELP and TYPE once, then its samples, each with
// the camera_serial label first.
class Exposition {
public:
  explicit Exposition(std::string serial) : serial_(escape_label(serial)) {}

  // A counter's `name` without _total: text format 0.0.4 names the family by its samples'
  // name, so the _total goes into HELP and TYPE too (as Prometheus' own clients write it).
  void family(std::string_view name, std::string_view type, std::string_view help) {
    family_ = name;
    if (type == "counter")
      family_ += "_total";
    out_ += "# HELP ";
    out_ += family_;
    out_ += ' ';
    out_ += help; // our own fixed texts: no backslash or line feed to escape
    out_ += "\n# TYPE ";
    out_ += family_;
    out_ += ' ';
    out_ += type;
    out_ += '\n';
  }

  // A sample of the current family: its name plus `suffix` ("_bucket", "_sum", ...).
  void sample(std::string_view suffix, const Labels &labels, const std::string &value) {
    out_ += family_;
    out_ += suffix;
    out_ += "{camera_serial=\"";
    out_ += serial_;
    out_ += '"';
    for (const auto &[k, v] : labels) {
      out_ += ',';
      out_ += k;
      out_ += "=\"";
      out_ += escape_label(v);
      out_ += '"';
    }
    out_ += "} ";
    out_ += value;
    out_ += '\n';
  }

  // Families of one sample.
  void counter(std::string_view name, std::string_view help, std::uint64_t v) {
    family(name, "counter", help);
    sample("", {}, number(v));
  }
  void gauge(std::string_view name, std::string_view help, double v) {
    family(name, "gauge", help);
    sample("", {}, number(v));
  }
  void gauge(std::string_view name, std::string_view help, std::uint64_t v) {
    family(name, "gauge", help);
    sample("", {}, number(v));
  }

  // A histogram in seconds from a LatencyStats' cumulative buckets (ms bounds).
  void histogram(std::string_view name, std::string_view help, const v1::LatencyStats &l) {
    family(name, "histogram", help);
    const int n = std::min(l.bucket_upper_ms_size(), l.bucket_counts_size());
    for (int i = 0; i < n; ++i)
      sample("_bucket", {{"le", number(l.bucket_upper_ms(i) / 1000.0)}}, number(l.bucket_counts(i)));
    sample("_bucket", {{"le", "+Inf"}}, number(l.count()));
    sample("_sum", {}, number(double(l.sum_ns()) / 1e9));
    sample("_count", {}, number(l.count()));
  }

  std::string take() { return std::move(out_); }

private:
  std::string serial_;
  std::string family_; // as written in HELP and TYPE
  std::string out_;
};

// "CAMERA_STATE_STREAMING" -> "streaming"
std::string state_label(std::string_view enum_name) {
  constexpr std::string_view prefix = "CAMERA_STATE_";
  if (enum_name.substr(0, prefix.size()) == prefix)
    enum_name.remove_prefix(prefix.size());
  std::string out(enum_name);
  for (char &c : out)
    if (c >= 'A' && c <= 'Z')
      c = char(c - 'A' + 'a');
  return out;
}

void camera_metrics(Exposition &e, const v1::StatusReply &s) {
  e.family("polard_camera_state", "gauge", "1 for the camera session's current state, 0 for the others (StatusReply.state)");
  const auto *states = v1::CameraState_descriptor();
  for (int i = 0; i < states->value_count(); ++i) {
    const auto *v = states->value(i);
    if (v->number() == v1::CAMERA_STATE_UNSPECIFIED)
      continue;
    e.sample("", {{"state", state_label(v->name())}}, number(std::uint64_t(s.state() == v->number() ? 1 : 0)));
  }
  e.gauge("polard_camera_state_since_timestamp_seconds",
          "When the current camera state was entered, Unix time (StatusReply.state_since_ns)",
          double(s.state_since_ns()) / 1e9);
  const auto &c = s.camera();
  e.family("polard_camera_info", "gauge", "The camera polard serves: 1, with its identity as labels (StatusReply.camera)");
  e.sample("",
           {{"vendor", c.vendor()},
            {"model", c.model()},
            {"firmware_version", c.firmware_version()},
            {"device_id", c.device_id()},
            {"address", c.address()}},
           "1");
  if (s.has_camera_temperature_c())
    e.gauge("polard_camera_temperature_celsius", "The camera's DeviceTemperature (StatusReply.camera_temperature_c)",
            s.camera_temperature_c());
  if (s.has_device_clock()) {
    const auto &t = s.device_clock();
    e.gauge("polard_camera_clock_drift_ppm",
            "The camera clock's rate against the host's, minus one, in ppm (StatusReply.device_clock.drift_ppm)",
            t.drift_ppm());
    e.gauge("polard_camera_clock_uncertainty_seconds",
            "How far the camera clock's mapping to host time may be off (StatusReply.device_clock.uncertainty_ns)",
            double(t.uncertainty_ns()) * 1e-9);
    e.counter("polard_camera_clock_resets",
              "Times the camera clock's mapping started again: camera restarts, clock steps (StatusReply.device_clock.resets)",
              t.resets());
  }
  if (s.has_trigger()) {
    const auto &t = s.trigger();
    e.gauge("polard_camera_waiting_for_trigger",
            "1 while the camera streams in trigger mode, waiting for its trigger (StatusReply.trigger.waiting)",
            std::uint64_t(t.waiting() ? 1 : 0));
    e.family("polard_triggers", "counter",
             "TriggerRequests polard fired, answered with their frame, or missed (no frame in time) (StatusReply.trigger)");
    e.sample("", {{"result", "sent"}}, number(t.triggers_sent()));
    e.sample("", {{"result", "answered"}}, number(t.triggers_answered()));
    e.sample("", {{"result", "missed"}}, number(t.triggers_missed()));
  }
  e.counter("polard_camera_reconnects", "Successful reopenings of the camera since start (StatusReply.reconnects)",
            s.reconnects());
  e.counter("polard_worker_crashes",
            "Camera worker processes that died or were killed since start (StatusReply.worker_crashes)",
            s.worker_crashes());
  e.counter("polard_worker_restarts",
            "Camera worker processes started after the first (StatusReply.worker_restarts)", s.worker_restarts());
}

void frame_metrics(Exposition &e, const v1::StatusReply &s) {
  e.counter("polard_frames_received", "Complete camera buffers since start (StatusReply.frames_received)",
            s.frames_received());
  e.counter("polard_frames_published", "Messages published on <serial>/polar since start (StatusReply.frames_published)",
            s.frames_published());
  // Every field of DropCounters, by reflection: a cause added to the proto appears here
  // without an edit (its field name is the cause).
  e.family("polard_frames_dropped", "counter", "Frames lost inside polard since start, by cause (StatusReply.drops)");
  const auto &drops = s.drops();
  const auto *d = drops.GetDescriptor();
  const auto *r = drops.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto *f = d->field(i);
    if (f->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_UINT64 && !f->is_repeated())
      e.sample("", {{"cause", f->name()}}, number(r->GetUInt64(drops, f)));
  }
  e.gauge("polard_fps_in", "Complete frames per second arriving from the camera, recent average (StatusReply.fps_in)",
          s.fps_in());
  e.gauge("polard_fps_out", "Messages per second published on <serial>/polar, recent average (StatusReply.fps_out)",
          s.fps_out());
  e.gauge("polard_queue_depth", "Frames waiting for processing now (StatusReply.queue_depth)",
          std::uint64_t(s.queue_depth()));
  e.gauge("polard_queue_capacity", "Frames the processing queue holds at most (StatusReply.queue_capacity)",
          std::uint64_t(s.queue_capacity()));
  e.histogram("polard_frame_latency_seconds",
              "Host arrival to publish of every frame since start (StatusReply.latency buckets)", s.latency());
  e.histogram("polard_processing_seconds",
              "Demosaicing alone of every frame since start (StatusReply.processing buckets)", s.processing());
}

void build_metrics(Exposition &e, const v1::StatusReply &s) {
  const auto &d = s.demosaic();
  e.family("polard_build_info", "gauge", "polard's version and how it demosaics: 1, with labels (StatusReply.daemon_version, demosaic, overload)");
  e.sample("",
           {{"version", s.daemon_version()},
            {"method", d.method()},
            {"kernel_tier", d.kernel_tier()},
            {"precision", d.precision()},
            {"model", d.model_name()},
            {"model_version", d.model_version()},
            {"model_sha256", d.model_sha256()},
            {"overload", s.overload()}},
           "1");
  e.gauge("polard_demosaic_threads", "Worker threads of the demosaic pool (StatusReply.demosaic.threads)",
          std::uint64_t(d.threads()));
  e.gauge("polard_uptime_seconds", "Seconds since polard started (StatusReply.uptime_s)", s.uptime_s());
}

void security_metrics(Exposition &e, const v1::StatusReply &s) {
  const auto &sec = s.security();
  e.family("polard_security_info", "gauge", "The sockets' authentication: 1, with labels (StatusReply.security)");
  e.sample("", {{"mechanism", sec.mechanism()}, {"insecure_remote", sec.insecure_remote() ? "true" : "false"}}, "1");
  e.gauge("polard_subscribers", "Subscribers connected to the publish socket now (StatusReply.security.subscribers)",
          std::uint64_t(sec.subscribers_size()));
  e.gauge("polard_authorized_keys", "CURVE keys in the authorised keys table now (StatusReply.security.authorized_keys)",
          std::uint64_t(sec.authorized_keys()));
  e.family("polard_handshakes_denied", "counter",
           "CURVE handshakes refused for an unknown key, by socket (StatusReply.security.subscribe_denied, control_denied)");
  e.sample("", {{"socket", "publish"}}, number(sec.subscribe_denied()));
  e.sample("", {{"socket", "control"}}, number(sec.control_denied()));
  e.counter("polard_handshakes_failed",
            "Connections refused before they offered a key, both sockets (StatusReply.security.handshakes_failed)",
            sec.handshakes_failed());
  e.counter("polard_requests_denied",
            "Control requests refused for their key's role (StatusReply.security.requests_denied)",
            sec.requests_denied());
}

void control_metrics(Exposition &e, const v1::StatusReply &s) {
  const auto &c = s.control();
  e.counter("polard_control_requests", "Control request messages received (StatusReply.control.requests)", c.requests());
  e.counter("polard_control_errors", "Control requests answered with an error, any code (StatusReply.control.errors)",
            c.errors());
  e.counter("polard_control_busy", "Control requests answered BUSY (StatusReply.control.busy)", c.busy());
  e.counter("polard_control_timeouts", "Control requests answered TIMEOUT (StatusReply.control.timeouts)", c.timeouts());
  e.counter("polard_control_replies_refused",
            "Replies replaced by BUSY at a reply byte limit (StatusReply.control.replies_refused)", c.replies_refused());
  e.counter("polard_control_requests_discarded",
            "Requests not answered because their client was cut off (StatusReply.control.requests_discarded)",
            c.requests_discarded());
  e.counter("polard_control_clients_cut_off", "Times a control client was cut off (StatusReply.control.clients_cut_off)",
            c.clients_cut_off());
  e.counter("polard_control_replies_undeliverable",
            "Replies whose client had gone (StatusReply.control.replies_undeliverable)", c.replies_undeliverable());
  e.counter("polard_control_memory_trims",
            "Times freed heap was given back after replies were released (StatusReply.control.memory_trims)",
            c.memory_trims());
  e.counter("polard_control_snapshots", "Snapshots served on the control socket (StatusReply.control.snapshots)",
            c.snapshots());
  e.counter("polard_control_snapshots_waited",
            "Snapshots asked while the camera was not streaming (StatusReply.control.snapshots_waited)",
            c.snapshots_waited());
  e.gauge("polard_control_reply_held_bytes", "Reply bytes ZeroMQ holds for control clients now (StatusReply.control.reply_bytes_held)",
          c.reply_bytes_held());
  e.gauge("polard_control_reply_held_peak_bytes",
          "The most reply bytes held at once since start (StatusReply.control.peak_reply_bytes_held)",
          c.peak_reply_bytes_held());
  e.gauge("polard_control_reply_limit_bytes", "Reply byte limit for all clients together (StatusReply.control.reply_bytes_limit)",
          c.reply_bytes_limit());
  e.gauge("polard_control_client_reply_limit_bytes",
          "Reply byte limit per client (StatusReply.control.client_reply_bytes_limit)", c.client_reply_bytes_limit());
  e.gauge("polard_control_clients_holding", "Clients with replies ZeroMQ still holds (StatusReply.control.clients_holding)",
          std::uint64_t(c.clients_holding()));
}

// Only once a recording was started (StatusReply.recording set); its counters are those of
// the running or last recording, so they start from 0 with each recording (a counter reset,
// as rate() expects).
void recording_metrics(Exposition &e, const v1::StatusReply &s) {
  if (!s.has_recording())
    return;
  const auto &r = s.recording();
  e.gauge("polard_recording_active", "1 while polard records itself (StatusReply.recording.active)",
          std::uint64_t(r.active() ? 1 : 0));
  e.counter("polard_recording_frames_written",
            "Frames written by the running or last recording (StatusReply.recording.frames_written)",
            r.frames_written());
  e.counter("polard_recording_frames_lost",
            "Frames offered but not written by the running or last recording (StatusReply.recording.frames_lost)",
            r.frames_lost());
  e.counter("polard_recording_written_bytes",
            "Sensor-code bytes handed to HDF5 by the running or last recording (StatusReply.recording.bytes_written)",
            r.bytes_written());
  e.gauge("polard_recording_queue_depth", "Frames waiting for the recording's writer now (StatusReply.recording.queue_depth)",
          std::uint64_t(r.queue_depth()));
  e.gauge("polard_recording_queue_capacity", "[record] queue_frames (StatusReply.recording.queue_capacity)",
          std::uint64_t(r.queue_capacity()));
  e.gauge("polard_recording_write_median_seconds",
          "One frame's append and flush, median (StatusReply.recording.write_ms_p50)", r.write_ms_p50() / 1000.0);
  e.gauge("polard_recording_duration_seconds",
          "Since the recording started, to its end once stopped (StatusReply.recording.seconds)", r.seconds());
}

// Only while [http] is on (StatusReply.http set).
void http_metrics(Exposition &e, const v1::StatusReply &s) {
  if (!s.has_http())
    return;
  const auto &h = s.http();
  e.family("polard_http_info", "gauge", "The web endpoint: 1, with labels (StatusReply.http)");
  e.sample("",
           {{"endpoint", h.endpoint()},
            {"tls", h.tls() ? "true" : "false"},
            {"token_required", h.token_required() ? "true" : "false"}},
           "1");
  e.gauge("polard_http_viewers", "Live streams open now (StatusReply.http.viewers)", std::uint64_t(h.viewers()));
  e.gauge("polard_http_max_viewers", "[http] max_viewers (StatusReply.http.max_viewers)", std::uint64_t(h.max_viewers()));
  e.gauge("polard_http_view_fps_limit", "[http] view_fps: pictures per second per viewer, at most (StatusReply.http.view_fps)",
          h.view_fps());
  e.counter("polard_http_viewers_opened", "Live streams opened since start (StatusReply.http.viewers_total)",
            h.viewers_total());
  e.counter("polard_http_viewers_refused", "Live streams refused because max_viewers were open (StatusReply.http.viewers_refused)",
            h.viewers_refused());
  e.counter("polard_http_viewers_dropped_slow",
            "Live streams disconnected because they stopped reading (StatusReply.http.viewers_dropped_slow)",
            h.viewers_dropped_slow());
  e.counter("polard_http_requests", "HTTP requests received, any path (StatusReply.http.requests)", h.requests());
  e.counter("polard_http_requests_denied", "HTTP requests refused for a missing or wrong token (StatusReply.http.requests_denied)",
            h.requests_denied());
  e.counter("polard_http_requests_rejected",
            "HTTP requests refused otherwise: 404, 405, 400 (StatusReply.http.requests_rejected)", h.requests_rejected());
  e.counter("polard_http_pictures_encoded", "View pictures (JPEG) encoded (StatusReply.http.pictures_encoded)",
            h.pictures_encoded());
  e.counter("polard_http_pictures_sent", "Pictures queued to viewers, all viewers (StatusReply.http.pictures_sent)",
            h.pictures_sent());
  e.counter("polard_http_pictures_skipped",
            "Newer pictures a viewer skipped because it had not taken the previous one (StatusReply.http.pictures_skipped)",
            h.pictures_skipped());
  e.counter("polard_http_response_bytes", "Response body bytes queued, all paths (StatusReply.http.bytes_sent)",
            h.bytes_sent());
  e.counter("polard_http_snapshots", "/snapshot.zip served (StatusReply.http.snapshots)", h.snapshots());
}

} // namespace

std::string metrics_text(const v1::StatusReply &status) {
  Exposition e(status.camera().serial());
  build_metrics(e, status);
  camera_metrics(e, status);
  frame_metrics(e, status);
  security_metrics(e, status);
  control_metrics(e, status);
  recording_metrics(e, status);
  http_metrics(e, status);
  return e.take();
}

} // namespace polar::web
