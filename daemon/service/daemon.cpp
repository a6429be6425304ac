#include "service/daemon.h"

#include <csignal>
#include <malloc.h>
#include <pthread.h>

#include "camera/drop_counters.h"
#include "camera/trigger_settings.h"
#include "config/config_checks.h"
#include "core/clock.h"
#include "core/log.h"
#include "publish/plane_encoding.h"
#include "security/security_files.h"
#include "service/feature_errors.h"

namespace polar {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kMmapThresholdBytes = 256 * 1024;

v1::CameraState wire_state(camera::CameraState s) { return v1::CameraState(int(s) + 1); }

v1::FeatureValue to_wire(const camera::FeatureValue &v) {
  v1::FeatureValue out;
  std::visit(
      [&](const auto &x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::int64_t>)
          out.set_int_value(x);
        else if constexpr (std::is_same_v<T, double>)
          out.set_float_value(x);
        else if constexpr (std::is_same_v<T, bool>)
          out.set_bool_value(x);
        else
          out.set_string_value(x);
      },
      v);
  return out;
}

camera::FeatureValue from_wire(const v1::FeatureValue &v) {
  switch (v.value_case()) {
  case v1::FeatureValue::kIntValue: return std::int64_t(v.int_value());
  case v1::FeatureValue::kFloatValue: return v.float_value();
  case v1::FeatureValue::kBoolValue: return v.bool_value();
  default: return v.string_value();
  }
}

v1::Feature wire_feature(const std::string &name, const camera::FeatureValue &value) {
  v1::Feature f;
  f.set_name(name);
  *f.mutable_value() = to_wire(value);
  if (const auto *spec = camera::find_allowed_feature(name)) {
    f.set_unit(std::string(spec->unit));
    f.set_writable(spec->writable);
  }
  return f;
}

} // namespace

Daemon::Daemon(DaemonConfig config) : config_(std::move(config)), started_(Clock::now()) {}

Daemon::~Daemon() {
  if (web_)
    web_->stop(); // no more status calls from the web thread
  control_.reset(); // no more handler calls
  trigger_.reset();
  if (recording_)
    recording_->shutdown();
  if (pipeline_)
    pipeline_->stop();
  web_stats_ = nullptr;
  web_.reset(); // after the pipeline: it no longer shows it frames
  if (camera_)
    camera_->stop();
}

void Daemon::block_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

namespace {

// `prefix` + message, unless the message already starts with it: the publisher's and the
// control server's messages mostly name their group themselves ("[publish] endpoint=...").
std::string with_prefix(const std::string &prefix, const std::string &message) {
  return message.rfind(prefix, 0) == 0 ? message : prefix + " " + message;
}

// "[publish] endpoint=tcp://*:5555 and [control] endpoint=tcp://0.0.0.0:5556": the endpoints
// other machines can reach without their protection (CURVE; for [http] TLS and a token).
std::string remote_endpoints(const DaemonConfig &c) {
  std::vector<std::string> remote;
  for (const auto &e : c.publish.endpoints)
    if (!c.security.curve() && !endpoint_is_loopback(e))
      remote.push_back("[publish] endpoint=" + e);
  if (!c.security.curve() && !endpoint_is_loopback(c.control.endpoint))
    remote.push_back("[control] endpoint=" + c.control.endpoint);
  if (c.http.enabled() && !http_endpoint_is_loopback(c.http.endpoint) && !http_secured(c.http))
    remote.push_back("[http] endpoint=" + c.http.endpoint);
  std::string text;
  for (std::size_t i = 0; i < remote.size(); ++i)
    text += (i == 0 ? "" : i + 1 == remote.size() ? " and " : ", ") + remote[i];
  return text;
}

// The effective config as key-file text: what recordings keep as their "config" attribute.
std::string config_text(const DaemonConfig &c) {
  std::string text, section;
  for (const auto &e : config_entries(c)) {
    if (e.section != section)
      text += (text.empty() ? "[" : "\n[") + (section = e.section) + "]\n";
    text += e.key + " = " + e.value + "\n";
  }
  return text;
}

// What a reload changes in the authorised keys, by name, for the log.
std::string key_changes(const security::AuthorizedKeys &before, const security::AuthorizedKeys &after) {
  auto names_missing = [](const security::AuthorizedKeys &from, const security::AuthorizedKeys &in) {
    std::string names;
    for (const auto &k : from.keys())
      if (!in.find(k.public_z85))
        names += (names.empty() ? "" : ", ") + k.name;
    return names;
  };
  const std::string added = names_missing(after, before), removed = names_missing(before, after);
  return std::to_string(after.size()) + " keys" + (added.empty() ? "" : "; added " + added) +
         (removed.empty() ? "" : "; removed " + removed);
}

} // namespace

Result<std::unique_ptr<Daemon>> Daemon::create(DaemonConfig config, const kernels::KernelSet &kernels) {
  // Frames, planes and snapshot replies are large and short-lived; a fixed mmap threshold
  // (glibc otherwise raises it to 32 MiB after the first such free) gives each of them its
  // own mapping, returned to the system when freed, instead of heap that stays with the
  // process after clients that held replies leave.
  ::mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
  std::unique_ptr<Daemon> d(new Daemon(std::move(config)));
  const DaemonConfig &c = d->config_;
  // CURVE: the ZAP handler serves before either socket binds (without one libzmq would let
  // every key in).
  auto loaded = security::load_security(c.security);
  if (!loaded.ok())
    return Status::error(with_prefix("[security]", loaded.message()));
  publish::PublisherOptions publisher_options;
  control::ControlServerOptions control_options;
  control_options.default_snapshot_planes = publish::snapshot_plane_kinds(c); // the web's /snapshot.zip gets the same
  if (*loaded) {
    auto authenticator = security::ZapAuthenticator::start(d->context_, (*loaded)->keys);
    if (!authenticator.ok())
      return Status::error(with_prefix("[security]", authenticator.message()));
    d->authenticator_ = std::move(*authenticator);
    d->authorized_keys_ = (*loaded)->keys;
    d->server_public_key_ = (*loaded)->server.public_z85;
    publisher_options.security = publish::PublishSecurity{(*loaded)->server, d->authenticator_.get()};
    control_options.security = control::ControlSecurity{(*loaded)->server, d->authenticator_.get()};
  }
  auto publisher = publish::FramePublisher::create(d->context_, c.publish, c.camera.serial, publisher_options);
  if (!publisher.ok())
    return Status::error(with_prefix("[publish]", publisher.message()));
  d->publisher_ = std::move(*publisher);

  camera::SupervisorOptions options;
  options.queue_capacity = c.queue.depth;
  // Latest-frame-wins needs the newest frame kept: a full queue drops its oldest one.
  options.drop_policy = c.queue.overload == OverloadPolicy::Latest ? DropPolicy::DropOldest : c.queue.drop_policy;
  // Aravis parses what arrives on the stream port from anyone: it runs in a disposable
  // child, restarted when a packet makes it abort (docs/camera-worker.md).
  options.isolation = camera::Isolation::Process;
  options.worker_command = {"/proc/self/exe", "--camera-worker"};
  options.worker_process_name = "polard";
  d->camera_ = std::make_unique<camera::CameraSupervisor>(c.camera, options);

  auto pipeline = FramePipeline::create(c, kernels, *d->camera_, *d->publisher_);
  if (!pipeline.ok())
    return pipeline.status();
  d->pipeline_ = std::move(*pipeline);
  d->trigger_ = std::make_unique<SoftwareTrigger>(*d->camera_, *d->pipeline_);

  d->recording_ = std::make_unique<FrameRecording>(*d->camera_, c.record, config_text(c));

  auto control = control::ControlServer::start(d->context_, c.control, *d, control_options);
  if (!control.ok())
    return Status::error(with_prefix("[control]", control.message()));
  d->control_ = std::move(*control);

  // [http] last: its thread may read status at once, and all of it exists by now. It is
  // still before the camera starts (run()), so a bind error fails start without it.
  if (c.http.enabled()) {
    auto web = web::WebServer::create(c, d->web_status_);
    if (!web.ok())
      return Status::error(with_prefix("[http]", web.message()));
    d->web_ = std::move(*web);
    d->web_stats_ = d->web_.get();
    d->pipeline_->set_observer(&d->web_->frame_observer());
  }
  return d;
}

std::string Daemon::web_endpoint() const { return web_ ? web_->endpoint() : std::string(); }

v1::StatusReply Daemon::WebStatus::status() {
  v1::StatusReply r = daemon_.status();
  daemon_.control_->fill_stats(*r.mutable_control());
  r.mutable_control()->set_snapshots_waited(daemon_.snapshots_waited_.load());
  return r;
}

const std::string &Daemon::publish_endpoint() const { return publisher_->endpoints().front(); }
const std::string &Daemon::control_endpoint() const { return control_->endpoint(); }

std::string Daemon::status_line() const {
  const auto cam = camera_->status();
  const auto pipe = pipeline_->status();
  char fps[64];
  std::snprintf(fps, sizeof fps, "%.1f fps in, %.1f fps out", pipe.fps_in, pipe.fps_out);
  std::string line = std::string(camera::camera_state_name(cam.state)) + ", " + fps;
  if (cam.state != camera::CameraState::Streaming && !cam.last_error.empty())
    line += " (" + cam.last_error + ")";
  return line;
}

int Daemon::run() {
  pipeline_->start();
  camera_->start();
  const DaemonConfig c = [&] {
    std::lock_guard lock(config_mutex_);
    return config_;
  }();
  if (insecure_remote(c))
    log_warning("polard", "serving " + remote_endpoints(c) +
                              " without authentication ([security] allow_insecure_remote = true): anyone who can "
                              "reach them can read every frame and change the camera (README, 'Remote access')");
  log_info("polard", "serving camera " + c.camera.serial + ": publishing on " + publish_endpoint() +
                         ", control on " + control_endpoint() +
                         (web_ ? ", web on " + web_->endpoint() : std::string()) +
                         (authenticator_ ? " (CURVE, " + std::to_string(authenticator_->key_count()) + " authorised keys)"
                                         : std::string()) +
                         ", demosaic " + c.demosaic.method + " (" +
                         pipeline_->status().demosaic.kernel_tier() + " kernels, " +
                         std::to_string(pipeline_->status().demosaic.threads()) + " threads)");
  systemd_.ready(status_line());

  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  const auto watchdog = systemd_.watchdog_interval();
  auto last_ping = Clock::now() - std::chrono::hours(1);
  for (;;) {
    timespec wait{0, 250'000'000};
    const int sig = sigtimedwait(&set, nullptr, &wait);
    if (sig == SIGTERM || sig == SIGINT) {
      log_info("polard", std::string("received ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") + ", stopping");
      break;
    }
    if (sig == SIGHUP) {
      std::string error;
      auto r = reload(false, error);
      if (!error.empty())
        log_error("polard", "reload failed, keeping the current config: " + error);
      else
        log_info("polard", "config reloaded (" + std::to_string(r.changed_keys_size()) + " keys changed)");
    }
    systemd_.status(status_line());
    // The watchdog is fed only while the pipeline threads are alive and looping; a camera
    // that is away is not a reason for systemd to restart us (the supervisor reconnects).
    if (watchdog && pipeline_->healthy() && Clock::now() - last_ping > *watchdog / 2) {
      systemd_.watchdog();
      last_ping = Clock::now();
    }
  }
  systemd_.stopping();
  if (web_)
    web_->stop(); // its thread reads status, which needs the control server
  control_.reset();
  trigger_.reset();
  recording_->shutdown(); // the queued frames written and the file closed before the camera stops
  pipeline_->stop();
  web_stats_ = nullptr;
  web_.reset(); // the pipeline no longer shows it frames
  camera_->stop();
  log_info("polard", "stopped");
  return 0;
}

v1::ConfigSummary Daemon::config_summary(const DaemonConfig &c) const {
  v1::ConfigSummary s;
  s.set_path(c.source);
  s.set_publish_endpoint(publish_endpoint());
  s.set_control_endpoint(control_endpoint());
  for (auto kind : publisher_->planes())
    s.add_planes(kind);
  s.set_dtype(publish::wire_dtype(c.publish.dtype));
  s.set_demosaic_method(c.demosaic.method);
  s.set_model(c.demosaic.method == "pfadn" ? c.demosaic.model : "");
  s.set_threads(pipeline_->status().demosaic.threads());
  for (const auto &e : config_entries(c)) {
    auto *entry = s.add_entries();
    entry->set_section(e.section);
    entry->set_key(e.key);
    entry->set_value(e.value);
  }
  return s;
}

v1::StatusReply Daemon::status() {
  const auto cam = camera_->status();
  const auto pipe = pipeline_->status();
  v1::StatusReply r;
  r.set_state(wire_state(cam.state));
  r.set_state_since_ns(realtime_ns() - std::uint64_t(cam.state_seconds * 1e9));
  r.set_last_error(cam.last_error);
  r.set_reconnects(cam.counters.reconnects);
  r.set_worker_crashes(cam.counters.worker_crashes);
  r.set_worker_restarts(cam.counters.worker_restarts);
  r.set_uptime_s(std::chrono::duration<double>(Clock::now() - started_).count());
  r.set_daemon_version(POLAR_VERSION);
  auto *info = r.mutable_camera();
  if (cam.info) {
    info->set_serial(cam.info->serial);
    info->set_vendor(cam.info->vendor);
    info->set_model(cam.info->model);
    info->set_firmware_version(cam.info->firmware_version);
    info->set_device_id(cam.info->device_id);
    info->set_address(cam.info->address);
    info->set_sensor_width(std::uint32_t(cam.info->sensor_width));
    info->set_sensor_height(std::uint32_t(cam.info->sensor_height));
  } else {
    std::lock_guard lock(config_mutex_);
    info->set_serial(config_.camera.serial);
  }
  if (cam.temperature_c)
    r.set_camera_temperature_c(*cam.temperature_c);
  if (pipe.device_clock)
    fill_device_time(*pipe.device_clock, *r.mutable_device_clock());
  {
    TriggerConfig t;
    {
      std::lock_guard lock(config_mutex_);
      t = config_.camera.trigger;
    }
    auto *trigger = r.mutable_trigger();
    trigger->set_mode(trigger_mode_name(t.mode));
    trigger->set_source(camera::trigger_source_of(t));
    trigger->set_waiting(t.mode != TriggerMode::Free && cam.state == camera::CameraState::Streaming);
    const auto n = trigger_->counters();
    trigger->set_triggers_sent(n.sent);
    trigger->set_triggers_answered(n.answered);
    trigger->set_triggers_missed(n.missed);
    const std::uint64_t now = realtime_ns();
    trigger->set_seconds_since_frame(pipe.last_arrival_ns == 0 || pipe.last_arrival_ns > now
                                         ? (pipe.last_arrival_ns == 0 ? -1.0 : 0.0)
                                         : double(now - pipe.last_arrival_ns) * 1e-9);
  }
  if (cam.ptp) {
    auto *ptp = r.mutable_ptp();
    ptp->set_enabled(cam.ptp->enabled);
    ptp->set_status(cam.ptp->status);
    if (cam.ptp->offset_from_master_ns)
      ptp->set_offset_from_master_ns(*cam.ptp->offset_from_master_ns);
    ptp->set_timescale(cam.ptp->tai ? "tai" : "utc");
    ptp->set_in_use(cam.ptp->slave());
  }
  r.set_fps_in(pipe.fps_in);
  r.set_fps_out(pipe.fps_out);
  r.set_frames_received(cam.counters.frames_good);
  r.set_frames_published(publisher_->counters().messages);
  auto *drops = r.mutable_drops();
  pipeline_->fill_drops(cam.counters, *drops);
  drops->set_publish_errors(publisher_->counters().publish_errors);
  auto fill_latency = [](const LatencyWindow::Summary &from, v1::LatencyStats &to) {
    to.set_p50_ns(from.p50);
    to.set_p90_ns(from.p90);
    to.set_p99_ns(from.p99);
    to.set_max_ns(from.max);
    to.set_samples(std::uint32_t(from.samples));
    for (std::size_t i = 0; i < kLatencyBucketsMs.size(); ++i) {
      to.add_bucket_upper_ms(kLatencyBucketsMs[i]);
      to.add_bucket_counts(from.buckets[i]);
    }
    to.set_count(from.count);
    to.set_sum_ns(from.sum_ns);
  };
  fill_latency(pipe.latency, *r.mutable_latency());
  fill_latency(pipe.processing, *r.mutable_processing());
  r.set_overload(overload_policy_name(pipe.overload));
  r.set_queue_depth(std::uint32_t(camera_->queue().size()));
  r.set_queue_capacity(std::uint32_t(camera_->queue().capacity()));
  *r.mutable_demosaic() = pipe.demosaic;
  {
    std::lock_guard lock(config_mutex_);
    *r.mutable_config() = config_summary(config_);
  }
  for (const auto &t : publisher_->topics())
    r.add_topics(t);
  // The control server adds its own counters to these.
  r.mutable_control()->set_snapshots_waited(snapshots_waited_.load());
  fill_security_stats(*r.mutable_security());
  if (auto recording = recording_->status())
    *r.mutable_recording() = std::move(*recording);
  if (auto *web = web_stats_.load())
    web->fill_stats(*r.mutable_http());
  return r;
}

void Daemon::fill_security_stats(v1::SecurityStats &stats) const {
  stats.set_mechanism(authenticator_ ? "curve" : "null");
  {
    std::lock_guard lock(config_mutex_);
    stats.set_insecure_remote(insecure_remote(config_));
  }
  if (authenticator_) {
    const auto n = authenticator_->counters();
    stats.set_authorized_keys(std::uint32_t(authenticator_->key_count()));
    stats.set_subscribe_denied(n.subscribe_denied);
    stats.set_control_denied(n.control_denied);
    stats.set_requests_denied(n.requests_denied);
  }
  stats.set_handshakes_failed(publisher_->handshakes_failed() + control_->counters().handshakes_failed);
  for (const auto &s : publisher_->subscribers()) {
    auto *out = stats.add_subscribers();
    out->set_peer_address(s.peer_address);
    out->set_key_name(s.key_name);
    if (s.role)
      out->set_role(std::string(security::role_name(*s.role)));
  }
}

void Daemon::get_features(const v1::GetFeatureRequest &request, control::Completion<v1::GetFeatureReply> done) {
  std::vector<std::string> names(request.names().begin(), request.names().end());
  auto shared = std::make_shared<control::Completion<v1::GetFeatureReply>>(std::move(done));
  camera_->get_features(std::move(names), [shared](camera::FeatureResult<camera::NamedFeatureValues> result) {
    if (camera::is_error(result))
      return (*shared)(to_control_error(camera::error_of(result)));
    v1::GetFeatureReply reply;
    for (const auto &[name, value] : camera::value_of(result))
      *reply.add_features() = wire_feature(name, value);
    (*shared)(std::move(reply));
  });
}

void Daemon::set_feature(const v1::SetFeatureRequest &request, control::Completion<v1::SetFeatureReply> done) {
  auto shared = std::make_shared<control::Completion<v1::SetFeatureReply>>(std::move(done));
  const std::string name = request.name();
  camera_->set_feature(name, from_wire(request.value()), [shared, name](camera::FeatureResult<camera::FeatureValue> r) {
    if (camera::is_error(r))
      return (*shared)(to_control_error(camera::error_of(r)));
    v1::SetFeatureReply reply;
    *reply.mutable_feature() = wire_feature(name, camera::value_of(r));
    log_info("control", "set " + name + " = " + camera::feature_value_text(camera::value_of(r)));
    (*shared)(std::move(reply));
  });
}

v1::ReloadConfigReply Daemon::reload(bool dry_run, std::string &error) {
  std::string source;
  {
    std::lock_guard lock(config_mutex_);
    source = config_.source;
  }
  v1::ReloadConfigReply reply;
  auto fresh = load_daemon_config(source);
  if (!fresh.ok()) {
    error = fresh.message();
    return reply;
  }
  // The checks of a start too (config/config_checks.h; our own ports are in use, so not
  // those): a reload must not accept a config the next start of polard would refuse.
  if (auto checked = check_daemon_environment(*fresh); !checked.ok()) {
    error = checked.message() + " (the running config is kept)";
    return reply;
  }
  // The [security] files are read every time: the authorised keys may have changed with
  // the path the same. A bad file refuses the whole reload and the running table stays.
  auto security_files = security::load_security(fresh->security);
  if (!security_files.ok()) {
    error = with_prefix("[security]", security_files.message()) + " (the running config is kept)";
    return reply;
  }
  // With CURVE running and still configured, the new table takes effect now; turning CURVE
  // on or off, or another server key, waits for the next start (the sockets have one mechanism).
  const bool keys_apply = authenticator_ && *security_files;
  if (keys_apply && (*security_files)->server.public_z85 != server_public_key_)
    reply.add_warnings("[security] server_secret_key " + fresh->security.server_secret_key +
                       " holds another key than the one polard serves with; it takes effect at the next start "
                       "of polard");
  std::lock_guard lock(config_mutex_);
  const auto before = config_entries(config_);
  const auto after = config_entries(*fresh);
  bool camera_changed = false, needs_restart = false, record_changed = false;
  auto value_of = [](const std::vector<ConfigEntry> &entries, const ConfigEntry &key) -> const std::string * {
    for (const auto &e : entries)
      if (e.section == key.section && e.key == key.key)
        return &e.value;
    return nullptr;
  };
  std::vector<ConfigEntry> keys = before;
  for (const auto &e : after)
    if (!value_of(before, e))
      keys.push_back(e);
  for (const auto &k : keys) {
    const std::string *a = value_of(before, k), *b = value_of(after, k);
    if (a && b && *a == *b)
      continue;
    reply.add_changed_keys(k.section + "." + k.key);
    if (k.section == "camera" && k.key != "serial")
      camera_changed = true;
    else if (k.section == "security" && k.key == "authorized_keys" && keys_apply)
      continue; // re-read below, as on every reload
    else if (k.section == "record")
      record_changed = true; // the next recording's
    else if (k.section != "log")
      needs_restart = true;
  }
  if (needs_restart)
    reply.add_warnings("changes outside [camera], [log] and [record] (and [camera] serial) take effect at the next "
                       "start of polard (systemctl restart polard@" + config_.camera.serial + ")");
  *reply.mutable_config() = config_summary(*fresh);
  if (dry_run)
    return reply;
  if (auto level = parse_log_level(fresh->log_level))
    set_log_level(*level);
  if (camera_changed) {
    CameraConfig cam = fresh->camera;
    cam.serial = config_.camera.serial;
    camera_->reconfigure(cam);
    reply.set_stream_restarted(true);
    config_.camera = cam;
  }
  config_.log_level = fresh->log_level;
  if (record_changed) {
    config_.record = fresh->record;
    recording_->reconfigure(config_.record, config_text(config_)); // a running recording keeps its own
  }
  if (keys_apply) {
    const std::string changes = key_changes(authorized_keys_, (*security_files)->keys);
    authorized_keys_ = (*security_files)->keys;
    authenticator_->replace_keys(std::move((*security_files)->keys));
    config_.security.authorized_keys = fresh->security.authorized_keys;
    const std::size_t cut = publisher_->disconnect_unauthorised();
    log_info("polard", "authorised keys re-read from " + config_.security.authorized_keys + ": " + changes +
                           (cut ? "; " + std::to_string(cut) + " subscribers cut off" : std::string()));
  }
  reply.set_applied(true);
  return reply;
}

void Daemon::reload_config(const v1::ReloadConfigRequest &request, control::Completion<v1::ReloadConfigReply> done) {
  std::string error;
  auto reply = reload(request.dry_run(), error);
  if (!error.empty())
    return done(control::ControlError{v1::ERROR_CODE_INVALID_VALUE, error, "config"});
  done(std::move(reply));
}

// A snapshot waits for the next frame whatever the camera's state: a camera that is
// reconnecting may well be back within the request's timeout (the supervisor reopens it),
// and the client asked to wait that long. Only at the deadline does the state matter.
void Daemon::snapshot(control::Completion<control::SnapshotFrame> done) {
  if (camera_->state() != camera::CameraState::Streaming)
    ++snapshots_waited_;
  pipeline_->request_snapshot(std::move(done));
}

void Daemon::start_recording(const v1::StartRecordingRequest &request,
                             control::Completion<v1::StartRecordingReply> done) {
  done(recording_->start(request));
}

void Daemon::stop_recording(const v1::StopRecordingRequest &, control::Completion<v1::StopRecordingReply> done) {
  recording_->stop(std::move(done));
}

void Daemon::trigger(const v1::TriggerRequest &request, control::Completion<control::SnapshotFrame> done) {
  TriggerConfig t;
  {
    std::lock_guard lock(config_mutex_);
    t = config_.camera.trigger;
  }
  trigger_->fire(request, t, std::move(done));
}

control::ControlError Daemon::trigger_expired(std::chrono::milliseconds timeout) {
  trigger_->note_expired();
  const auto cam = camera_->status();
  return {v1::ERROR_CODE_TIMEOUT,
          "no frame arrived within " + std::to_string(timeout.count()) + " ms (trigger.timeout_ms) of the trigger; the camera is " +
              std::string(camera::camera_state_name(cam.state)) +
              (cam.last_error.empty() ? std::string() : " (" + cam.last_error + ")"),
          "trigger.timeout_ms"};
}

control::ControlError Daemon::snapshot_expired(std::chrono::milliseconds timeout) {
  const auto cam = camera_->status();
  const std::string waited = std::to_string(timeout.count()) + " ms (snapshot.timeout_ms)";
  if (cam.state != camera::CameraState::Streaming)
    return {v1::ERROR_CODE_UNAVAILABLE,
            "no frame within " + waited + ": the camera is " + std::string(camera::camera_state_name(cam.state)) +
                (cam.last_error.empty() ? std::string() : " (" + cam.last_error + ")"),
            ""};
  return {v1::ERROR_CODE_TIMEOUT, "no complete frame arrived within " + waited + " although the camera is Streaming",
          ""};
}

} // namespace polar
