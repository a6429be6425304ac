#include "camera/worker_messages.h"

#include "core/pixel_format.h"
#include "polar/v1/camera_worker.pb.h"

namespace polar::camera {
namespace {

namespace pb = polar::v1::worker;

Status refuse(const std::string &what) { return Status::error("camera worker message refused: " + what); }

std::string num(std::uint64_t v) { return std::to_string(v); }

// Text from the worker, capped; control characters become '?' so that a line cannot
// forge another log line (newlines) or terminal escapes.
Result<std::string> checked_text(const std::string &text, const char *field) {
  if (text.size() > kMaxWorkerTextBytes)
    return refuse(std::string(field) + " is " + num(text.size()) + " bytes; at most " + num(kMaxWorkerTextBytes));
  std::string out = text;
  for (char &c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      c = '?';
  return out;
}

Result<CameraState> checked_state(std::uint32_t value, const char *field) {
  if (value >= std::uint32_t(kCameraStateCount))
    return refuse(std::string(field) + "=" + num(value) + " is not a camera state (0.." +
                  num(kCameraStateCount - 1) + ")");
  return CameraState(value);
}

// A geometry announced by the worker, checked; the mosaic phase is computed here.
Result<FrameGeometry> checked_geometry(const pb::Geometry &g) {
  FrameGeometry out;
  Result<const PixelFormatInfo *> format = find_pixel_format(g.pixel_format());
  if (!format)
    return refuse("geometry pixel_format '" + g.pixel_format().substr(0, 64) + "' is not one of " +
                  supported_pixel_format_names());
  const struct {
    const char *name;
    std::int32_t value, min, max;
  } sides[] = {{"width", g.width(), 2, kMaxWorkerFrameSide},
               {"height", g.height(), 2, kMaxWorkerFrameSide},
               {"offset_x", g.offset_x(), 0, kMaxWorkerFrameSide},
               {"offset_y", g.offset_y(), 0, kMaxWorkerFrameSide}};
  for (const auto &s : sides)
    if (s.value < s.min || s.value > s.max)
      return refuse(std::string("geometry ") + s.name + "=" + std::to_string(s.value) + " is outside " +
                    std::to_string(s.min) + ".." + std::to_string(s.max));
  if (g.width() % 2 || g.height() % 2)
    return refuse("geometry " + std::to_string(g.width()) + "x" + std::to_string(g.height()) +
                  " has an odd side (the polarizer mosaic is 2x2)");
  out.width = g.width();
  out.height = g.height();
  out.offset_x = g.offset_x();
  out.offset_y = g.offset_y();
  out.reverse_x = g.reverse_x();
  out.reverse_y = g.reverse_y();
  out.format = *format;
  out.phase = MosaicPhase::for_region(out.offset_x, out.offset_y, out.width, out.height, out.reverse_x, out.reverse_y);
  return out;
}

void to_proto(const FrameGeometry &g, pb::Geometry &out) {
  out.set_width(g.width);
  out.set_height(g.height);
  out.set_offset_x(g.offset_x);
  out.set_offset_y(g.offset_y);
  out.set_reverse_x(g.reverse_x);
  out.set_reverse_y(g.reverse_y);
  if (g.format)
    out.set_pixel_format(std::string(g.format->name));
}

void to_proto(const FeatureValue &v, pb::FeatureValueMsg &out) {
  if (const auto *i = std::get_if<std::int64_t>(&v))
    out.set_int_value(*i);
  else if (const auto *d = std::get_if<double>(&v))
    out.set_float_value(*d);
  else if (const auto *b = std::get_if<bool>(&v))
    out.set_bool_value(*b);
  else
    out.set_string_value(std::get<std::string>(v));
}

Result<FeatureValue> from_proto(const pb::FeatureValueMsg &v, const char *field) {
  switch (v.value_case()) {
  case pb::FeatureValueMsg::kIntValue:
    return FeatureValue(v.int_value());
  case pb::FeatureValueMsg::kFloatValue:
    return FeatureValue(v.float_value());
  case pb::FeatureValueMsg::kBoolValue:
    return FeatureValue(v.bool_value());
  case pb::FeatureValueMsg::kStringValue: {
    Result<std::string> s = checked_text(v.string_value(), field);
    if (!s)
      return s.status();
    return FeatureValue(*s);
  }
  default:
    return refuse(std::string(field) + " has no value");
  }
}

void to_proto(const CameraConfig &c, pb::WorkerCamera &out) {
  out.set_serial(c.serial);
  if (c.pixel_format)
    out.set_pixel_format(*c.pixel_format);
  if (c.exposure_us)
    out.set_exposure_us(*c.exposure_us);
  if (c.gain_db)
    out.set_gain_db(*c.gain_db);
  if (c.frame_rate)
    out.set_frame_rate(*c.frame_rate);
  if (c.width)
    out.set_width(*c.width);
  if (c.height)
    out.set_height(*c.height);
  if (c.offset_x)
    out.set_offset_x(*c.offset_x);
  if (c.offset_y)
    out.set_offset_y(*c.offset_y);
  if (c.reverse_x)
    out.set_reverse_x(*c.reverse_x);
  if (c.reverse_y)
    out.set_reverse_y(*c.reverse_y);
  out.set_packet_size(c.packet_size);
  out.set_buffers(c.buffers);
  out.set_lost_after_s(c.lost_after_s);
  out.set_reconnect_max_backoff_s(c.reconnect_max_backoff_s);
  out.set_trigger_mode(std::uint32_t(c.trigger.mode));
  out.set_trigger_line(c.trigger.line);
  out.set_trigger_activation(c.trigger.activation);
  out.set_trigger_delay_us(c.trigger.delay_us);
  out.set_trigger_delay_given(c.trigger.delay_given);
  if (c.ptp.enable)
    out.set_ptp_enable(*c.ptp.enable);
  out.set_ptp_utc(!c.ptp.tai);
}

CameraConfig from_proto(const pb::WorkerCamera &c) {
  CameraConfig out;
  out.serial = c.serial();
  if (c.has_pixel_format())
    out.pixel_format = c.pixel_format();
  if (c.has_exposure_us())
    out.exposure_us = c.exposure_us();
  if (c.has_gain_db())
    out.gain_db = c.gain_db();
  if (c.has_frame_rate())
    out.frame_rate = c.frame_rate();
  if (c.has_width())
    out.width = c.width();
  if (c.has_height())
    out.height = c.height();
  if (c.has_offset_x())
    out.offset_x = c.offset_x();
  if (c.has_offset_y())
    out.offset_y = c.offset_y();
  // Absent is `leave`, not CameraConfig's default of false.
  out.reverse_x = c.has_reverse_x() ? std::optional<bool>(c.reverse_x()) : std::nullopt;
  out.reverse_y = c.has_reverse_y() ? std::optional<bool>(c.reverse_y()) : std::nullopt;
  out.packet_size = c.packet_size();
  out.buffers = c.buffers();
  out.lost_after_s = c.lost_after_s();
  out.reconnect_max_backoff_s = c.reconnect_max_backoff_s();
  // The parent is trusted; a mode it cannot have sent free-runs rather than triggering.
  out.trigger.mode = c.trigger_mode() <= std::uint32_t(TriggerMode::Hardware) ? TriggerMode(c.trigger_mode())
                                                                               : TriggerMode::Free;
  out.trigger.line = c.trigger_line();
  out.trigger.activation = c.trigger_activation();
  out.trigger.delay_us = c.trigger_delay_us();
  out.trigger.delay_given = c.trigger_delay_given();
  out.ptp.enable = c.has_ptp_enable() ? std::optional<bool>(c.ptp_enable()) : std::nullopt;
  out.ptp.tai = !c.ptp_utc();
  return out;
}

template <typename Message> std::string serialize(const Message &m) {
  std::string out;
  m.SerializeToString(&out);
  return out;
}

Result<WorkerMessage> decode_frame(const pb::Frame &f) {
  Result<FrameGeometry> g = checked_geometry(f.geometry());
  if (!g)
    return g.status();
  if (f.frame_id() == 0)
    return refuse("frame_id 0 (block ids start at 1)");
  // polard numbers sessions as the dead workers' sessions plus this one's: keep that sum sane.
  if (f.session() == 0 || f.session() > kMaxWorkerSession)
    return refuse("frame session=" + num(f.session()) + " is outside 1.." + num(kMaxWorkerSession));
  const std::uint64_t expected = image_bytes(*g->format, g->width, g->height);
  if (f.bytes() != expected)
    return refuse("frame bytes=" + num(f.bytes()) + ", but " + std::to_string(g->width) + "x" +
                  std::to_string(g->height) + " " + std::string(g->format->name) + " is " + num(expected) + " bytes");
  WorkerFrame out;
  out.ring = f.ring();
  out.slot = f.slot();
  out.bytes = f.bytes();
  out.frame_id = f.frame_id();
  out.session = f.session();
  out.timestamp_ns = f.timestamp_ns();
  out.host_timestamp_ns = f.host_timestamp_ns();
  out.geometry = *g;
  out.exposure_us = f.exposure_us();
  out.gain_db = f.gain_db();
  return WorkerMessage(out);
}

Result<WorkerMessage> decode_ring(const pb::Ring &r) {
  if (r.slots() < 1 || r.slots() > kMaxWorkerRingSlots)
    return refuse("ring slots=" + num(r.slots()) + " is outside 1.." + num(kMaxWorkerRingSlots));
  if (r.slot_bytes() < 1 || r.slot_bytes() > kMaxWorkerSlotBytes)
    return refuse("ring slot_bytes=" + num(r.slot_bytes()) + " is outside 1.." + num(kMaxWorkerSlotBytes));
  return WorkerMessage(WorkerRing{r.ring(), r.slots(), r.slot_bytes()});
}

Result<WorkerMessage> decode_status(const pb::StatusMsg &s) {
  WorkerStatus out;
  CameraStatus &st = out.status;
  Result<CameraState> state = checked_state(s.state(), "status state");
  if (!state)
    return state.status();
  st.state = *state;
  const pb::Counters &c = s.counters();
  st.counters.frames_good = c.frames_good();
  st.counters.frames_incomplete = c.frames_incomplete();
  st.counters.frames_timeout = c.frames_timeout();
  st.counters.frames_mismatch = c.frames_mismatch();
  st.counters.frames_other = c.frames_other();
  st.counters.frames_dropped = c.frames_dropped();
  st.counters.frames_missing = c.frames_missing();
  st.counters.stream_underruns = c.stream_underruns();
  st.counters.losses = c.losses();
  st.counters.reconnects = c.reconnects();
  st.counters.open_failures = c.open_failures();
  st.counters.pending_teardowns = c.pending_teardowns();
  Result<std::string> last_error = checked_text(s.last_error(), "status last_error");
  if (!last_error)
    return last_error.status();
  st.last_error = *last_error;
  if (s.session() > kMaxWorkerSession)
    return refuse("status session=" + num(s.session()) + " is outside 0.." + num(kMaxWorkerSession));
  st.session = s.session();
  st.last_outage_s = s.last_outage_s();
  if (s.has_info()) {
    const pb::Info &i = s.info();
    CameraInfo info;
    for (const auto &[field, in, name] :
         {std::tuple{&info.device_id, &i.device_id(), "info device_id"}, std::tuple{&info.vendor, &i.vendor(), "info vendor"},
          std::tuple{&info.model, &i.model(), "info model"}, std::tuple{&info.serial, &i.serial(), "info serial"},
          std::tuple{&info.firmware_version, &i.firmware_version(), "info firmware_version"},
          std::tuple{&info.protocol, &i.protocol(), "info protocol"},
          std::tuple{&info.address, &i.address(), "info address"}}) {
      Result<std::string> t = checked_text(*in, name);
      if (!t)
        return t.status();
      *field = *t;
    }
    info.sensor_width = i.sensor_width();
    info.sensor_height = i.sensor_height();
    info.has_temperature = i.has_temperature();
    info.packet_size = i.packet_size();
    st.info = info;
  }
  if (s.has_geometry()) {
    Result<FrameGeometry> g = checked_geometry(s.geometry());
    if (!g)
      return g.status();
    st.geometry = *g;
  }
  st.exposure_us = s.exposure_us();
  st.gain_db = s.gain_db();
  st.frame_rate = s.frame_rate();
  if (s.has_temperature_c())
    st.temperature_c = s.temperature_c();
  if (!s.ptp_status().empty()) {
    Result<std::string> ptp = checked_text(s.ptp_status(), "status ptp_status");
    if (!ptp)
      return ptp.status();
    st.ptp = PtpReading{s.ptp_enabled(), *ptp,
                        s.has_ptp_offset_ns() ? std::optional<std::int64_t>(s.ptp_offset_ns()) : std::nullopt,
                        s.ptp_tai(), s.ptp_to_realtime_ns()};
  }
  return WorkerMessage(out);
}

Result<WorkerMessage> decode_reply(const pb::FeatureReply &r) {
  WorkerReply out;
  out.id = r.id();
  if (r.has_error()) {
    const pb::FeatureErrorMsg &e = r.error();
    if (e.code() > std::uint32_t(FeatureErrorCode::ReadOnly))
      return refuse("reply error code=" + num(e.code()) + " is not a feature error code (0.." +
                    num(std::uint32_t(FeatureErrorCode::ReadOnly)) + ")");
    Result<std::string> feature = checked_text(e.feature(), "reply error feature");
    if (!feature)
      return feature.status();
    Result<std::string> message = checked_text(e.message(), "reply error message");
    if (!message)
      return message.status();
    out.result = FeatureError{FeatureErrorCode(e.code()), *feature, *message};
    return WorkerMessage(out);
  }
  if (r.values_size() > 64)
    return refuse("reply has " + std::to_string(r.values_size()) + " values; at most 64");
  NamedFeatureValues values;
  for (const pb::NamedValue &v : r.values()) {
    Result<std::string> name = checked_text(v.name(), "reply value name");
    if (!name)
      return name.status();
    Result<FeatureValue> value = from_proto(v.value(), "reply value");
    if (!value)
      return value.status();
    values.emplace_back(*name, *value);
  }
  out.result = std::move(values);
  return WorkerMessage(out);
}

} // namespace

Result<WorkerMessage> decode_worker_message(std::span<const std::uint8_t> bytes) {
  if (bytes.size() > kMaxWorkerMessageBytes)
    return refuse(num(bytes.size()) + " bytes; at most " + num(kMaxWorkerMessageBytes));
  pb::FromWorker m;
  if (!m.ParseFromArray(bytes.data(), int(bytes.size())))
    return refuse("not a FromWorker message (" + num(bytes.size()) + " bytes)");
  switch (m.body_case()) {
  case pb::FromWorker::kFrame:
    return decode_frame(m.frame());
  case pb::FromWorker::kRing:
    return decode_ring(m.ring());
  case pb::FromWorker::kState: {
    Result<CameraState> from = checked_state(m.state().from_state(), "state from_state");
    if (!from)
      return from.status();
    Result<CameraState> to = checked_state(m.state().to_state(), "state to_state");
    if (!to)
      return to.status();
    Result<std::string> reason = checked_text(m.state().reason(), "state reason");
    if (!reason)
      return reason.status();
    return WorkerMessage(WorkerStateChange{*from, *to, *reason});
  }
  case pb::FromWorker::kStatus:
    return decode_status(m.status());
  case pb::FromWorker::kReply:
    return decode_reply(m.reply());
  case pb::FromWorker::kLog: {
    if (m.log().level() > std::uint32_t(LogLevel::Error))
      return refuse("log level=" + num(m.log().level()) + " is outside 0..3");
    Result<std::string> text = checked_text(m.log().text(), "log text");
    if (!text)
      return text.status();
    return WorkerMessage(WorkerLog{LogLevel(m.log().level()), *text});
  }
  default:
    return refuse("a FromWorker message without a body");
  }
}

namespace {

bool value_has_type(const FeatureValue &v, FeatureType type) {
  switch (type) {
  case FeatureType::Integer:
    return std::holds_alternative<std::int64_t>(v);
  case FeatureType::Float:
    return std::holds_alternative<double>(v);
  case FeatureType::Boolean:
  case FeatureType::Command: // executed by a set of true
    return std::holds_alternative<bool>(v);
  case FeatureType::Enumeration:
    return std::holds_alternative<std::string>(v);
  }
  return false;
}

} // namespace

std::string reply_mismatch(const std::vector<std::string> &asked, const NamedFeatureValues &values) {
  if (values.size() != asked.size())
    return std::to_string(values.size()) + " values for " + std::to_string(asked.size()) + " names";
  for (std::size_t i = 0; i < asked.size(); ++i) {
    if (values[i].first != asked[i])
      return "value " + std::to_string(i) + " is named '" + values[i].first.substr(0, 64) + "', asked '" + asked[i] + "'";
    const FeatureSpec *spec = find_allowed_feature(asked[i]);
    if (!spec)
      return "'" + asked[i] + "' is not an allow-listed feature";
    if (!value_has_type(values[i].second, spec->type))
      return asked[i] + " is not of type " + std::string(feature_type_name(spec->type));
  }
  return {};
}

void FrameAcceptor::reset() {
  ring_.reset();
  session_ = 0;
  last_id_.reset();
  new_session_ = false;
}

FrameVerdict FrameAcceptor::accept(const WorkerFrame &f) {
  new_session_ = false;
  const auto protocol = [](const std::string &why) {
    return FrameVerdict{FrameVerdict::ProtocolError, "camera worker broke the protocol: " + why};
  };
  const auto refused = [](const std::string &why) { return FrameVerdict{FrameVerdict::Refused, "frame refused: " + why}; };
  if (!ring_)
    return protocol("frame before any ring was announced");
  if (f.ring != ring_->ring)
    return protocol("frame in ring " + num(f.ring) + "; the current ring is " + num(ring_->ring));
  if (f.slot >= ring_->slots)
    return protocol("frame slot=" + num(f.slot) + " is outside 0.." + num(ring_->slots - 1));
  if (f.bytes > ring_->slot_bytes)
    return protocol("frame bytes=" + num(f.bytes) + " exceed the slot size " + num(ring_->slot_bytes));
  if (f.session < session_)
    return protocol("frame of session " + num(f.session) + " after session " + num(session_));
  if (f.session == session_ && last_id_) {
    if (f.frame_id == *last_id_)
      return refused("frame id " + num(f.frame_id) + " again (session " + num(f.session) + ")");
    if (!frame_id_ahead(*last_id_, f.frame_id))
      return refused("frame id " + num(f.frame_id) + " is not ahead of " + num(*last_id_) + " (session " +
                     num(f.session) + "; a 16-bit id must be 1..32767 ahead, modulo 65535)");
  }
  new_session_ = f.session != session_ || !last_id_;
  session_ = f.session;
  last_id_ = f.frame_id;
  return {};
}

// ------------------------------------------------------------ encoders

std::string encode_frame(const WorkerFrame &f) {
  pb::FromWorker m;
  pb::Frame &out = *m.mutable_frame();
  out.set_ring(f.ring);
  out.set_slot(f.slot);
  out.set_bytes(f.bytes);
  out.set_frame_id(f.frame_id);
  out.set_session(f.session);
  out.set_timestamp_ns(f.timestamp_ns);
  out.set_host_timestamp_ns(f.host_timestamp_ns);
  to_proto(f.geometry, *out.mutable_geometry());
  out.set_exposure_us(f.exposure_us);
  out.set_gain_db(f.gain_db);
  return serialize(m);
}

std::string encode_ring(const WorkerRing &r) {
  pb::FromWorker m;
  m.mutable_ring()->set_ring(r.ring);
  m.mutable_ring()->set_slots(r.slots);
  m.mutable_ring()->set_slot_bytes(r.slot_bytes);
  return serialize(m);
}

std::string encode_state_change(CameraState from, CameraState to, std::string_view reason) {
  pb::FromWorker m;
  m.mutable_state()->set_from_state(std::uint32_t(from));
  m.mutable_state()->set_to_state(std::uint32_t(to));
  m.mutable_state()->set_reason(std::string(reason.substr(0, kMaxWorkerTextBytes)));
  return serialize(m);
}

std::string encode_status(const CameraStatus &st) {
  pb::FromWorker m;
  pb::StatusMsg &s = *m.mutable_status();
  s.set_state(std::uint32_t(st.state));
  pb::Counters &c = *s.mutable_counters();
  c.set_frames_good(st.counters.frames_good);
  c.set_frames_incomplete(st.counters.frames_incomplete);
  c.set_frames_timeout(st.counters.frames_timeout);
  c.set_frames_mismatch(st.counters.frames_mismatch);
  c.set_frames_other(st.counters.frames_other);
  c.set_frames_dropped(st.counters.frames_dropped);
  c.set_frames_missing(st.counters.frames_missing);
  c.set_stream_underruns(st.counters.stream_underruns);
  c.set_losses(st.counters.losses);
  c.set_reconnects(st.counters.reconnects);
  c.set_open_failures(st.counters.open_failures);
  c.set_pending_teardowns(st.counters.pending_teardowns);
  s.set_last_error(st.last_error.substr(0, kMaxWorkerTextBytes));
  s.set_session(st.session);
  s.set_last_outage_s(st.last_outage_s);
  if (st.info) {
    pb::Info &i = *s.mutable_info();
    const auto cut = [](const std::string &t) { return t.substr(0, kMaxWorkerTextBytes); };
    i.set_device_id(cut(st.info->device_id));
    i.set_vendor(cut(st.info->vendor));
    i.set_model(cut(st.info->model));
    i.set_serial(cut(st.info->serial));
    i.set_firmware_version(cut(st.info->firmware_version));
    i.set_protocol(cut(st.info->protocol));
    i.set_address(cut(st.info->address));
    i.set_sensor_width(st.info->sensor_width);
    i.set_sensor_height(st.info->sensor_height);
    i.set_has_temperature(st.info->has_temperature);
    i.set_packet_size(st.info->packet_size);
  }
  if (st.geometry && st.geometry->format)
    to_proto(*st.geometry, *s.mutable_geometry());
  s.set_exposure_us(st.exposure_us);
  s.set_gain_db(st.gain_db);
  s.set_frame_rate(st.frame_rate);
  if (st.temperature_c)
    s.set_temperature_c(*st.temperature_c);
  if (st.ptp) {
    s.set_ptp_status(st.ptp->status.substr(0, kMaxWorkerTextBytes));
    s.set_ptp_enabled(st.ptp->enabled);
    if (st.ptp->offset_from_master_ns)
      s.set_ptp_offset_ns(*st.ptp->offset_from_master_ns);
    s.set_ptp_tai(st.ptp->tai);
    s.set_ptp_to_realtime_ns(st.ptp->to_realtime_ns);
  }
  return serialize(m);
}

std::string encode_reply(std::uint64_t id, const FeatureResult<NamedFeatureValues> &result) {
  pb::FromWorker m;
  pb::FeatureReply &r = *m.mutable_reply();
  r.set_id(id);
  if (is_error(result)) {
    const FeatureError &e = error_of(result);
    r.mutable_error()->set_code(std::uint32_t(e.code));
    r.mutable_error()->set_feature(e.feature.substr(0, kMaxWorkerTextBytes));
    r.mutable_error()->set_message(e.message.substr(0, kMaxWorkerTextBytes));
  } else {
    for (const auto &[name, value] : value_of(result)) {
      pb::NamedValue &v = *r.add_values();
      v.set_name(name);
      to_proto(value, *v.mutable_value());
    }
  }
  return serialize(m);
}

std::string encode_log(LogLevel level, std::string_view text) {
  pb::FromWorker m;
  m.mutable_log()->set_level(std::uint32_t(level));
  m.mutable_log()->set_text(std::string(text.substr(0, kMaxWorkerTextBytes)));
  return serialize(m);
}

// ------------------------------------------------------------ parent -> worker

std::string encode_start(const CameraConfig &camera, const SupervisorOptions &o, int ring_slots) {
  pb::ToWorker m;
  pb::WorkerStart &s = *m.mutable_start();
  to_proto(camera, *s.mutable_camera());
  s.set_queue_capacity(o.queue_capacity);
  s.set_poll_interval_ms(int(o.poll_interval.count()));
  s.set_initial_backoff_s(o.initial_backoff.count());
  s.set_teardown_grace_ms(int(o.teardown_grace.count()));
  s.set_max_pending_requests(o.max_pending_requests);
  s.set_ring_slots(ring_slots);
  return serialize(m);
}

std::string encode_request(const WorkerFeatureRequest &request) {
  pb::ToWorker m;
  pb::FeatureRequestMsg &r = *m.mutable_request();
  r.set_id(request.id);
  for (const auto &name : request.get_names)
    r.add_get_names(name);
  if (request.get_names.empty()) {
    r.set_set_name(request.set_name);
    to_proto(request.set_value, *r.mutable_set_value());
  }
  return serialize(m);
}

std::string encode_release(std::uint64_t ring, std::uint32_t slot) {
  pb::ToWorker m;
  m.mutable_release()->set_ring(ring);
  m.mutable_release()->set_slot(slot);
  return serialize(m);
}

std::string encode_reconfigure(const CameraConfig &camera) {
  pb::ToWorker m;
  to_proto(camera, *m.mutable_reconfigure());
  return serialize(m);
}

std::string encode_stop() {
  pb::ToWorker m;
  m.set_stop(true);
  return serialize(m);
}

Result<ParentMessage> decode_parent_message(std::span<const std::uint8_t> bytes) {
  pb::ToWorker m;
  if (bytes.size() > kMaxWorkerMessageBytes || !m.ParseFromArray(bytes.data(), int(bytes.size())))
    return Status::error("camera worker: not a ToWorker message (" + num(bytes.size()) + " bytes)");
  switch (m.body_case()) {
  case pb::ToWorker::kStart: {
    const pb::WorkerStart &s = m.start();
    WorkerStartOptions out;
    out.camera = from_proto(s.camera());
    out.options.queue_capacity = s.queue_capacity();
    out.options.poll_interval = std::chrono::milliseconds(s.poll_interval_ms());
    out.options.initial_backoff = std::chrono::duration<double>(s.initial_backoff_s());
    out.options.teardown_grace = std::chrono::milliseconds(s.teardown_grace_ms());
    out.options.max_pending_requests = s.max_pending_requests();
    out.ring_slots = s.ring_slots();
    return ParentMessage(std::move(out));
  }
  case pb::ToWorker::kRequest: {
    const pb::FeatureRequestMsg &r = m.request();
    WorkerFeatureRequest out;
    out.id = r.id();
    out.get_names.assign(r.get_names().begin(), r.get_names().end());
    if (out.get_names.empty()) {
      out.set_name = r.set_name();
      Result<FeatureValue> v = from_proto(r.set_value(), "request set_value");
      if (!v)
        return v.status();
      out.set_value = *v;
    }
    return ParentMessage(std::move(out));
  }
  case pb::ToWorker::kReconfigure:
    return ParentMessage(WorkerReconfigure{from_proto(m.reconfigure())});
  case pb::ToWorker::kRelease:
    return ParentMessage(WorkerRelease{m.release().ring(), m.release().slot()});
  case pb::ToWorker::kStop:
    return ParentMessage(WorkerStop{});
  default:
    return Status::error("camera worker: a ToWorker message without a body");
  }
}

} // namespace polar::camera
