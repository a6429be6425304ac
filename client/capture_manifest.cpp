#include "capture_manifest.h"

#include <algorithm>
#include <sstream>

#include "recorded_frame.h" // json_string
#include "trigger_time.h"

namespace polarctl {

CapturedCamera captured_camera(const polar::v1::FrameHeader &header, const std::string &endpoint,
                               const std::string &directory) {
  CapturedCamera c;
  c.serial = header.camera_serial();
  c.endpoint = endpoint;
  c.directory = directory;
  c.frame_id = header.frame_id();
  c.timestamp_ns = header.timestamp_ns();
  c.host_timestamp_ns = header.host_timestamp_ns();
  if (header.has_device_time() && header.device_time().host_ns() != 0) {
    const auto &d = header.device_time();
    const std::string name = polar::v1::DeviceTime::Source_Name(d.source());
    c.device_time = MappedTime{d.host_ns(), d.uncertainty_ns(), name.starts_with("SOURCE_") ? name.substr(7) : name};
  }
  const auto &t = header.trigger();
  c.trigger_id = t.trigger_id();
  c.scheduled_ns = t.scheduled_ns();
  c.issued_ns = t.issued_ns();
  c.acknowledged_ns = t.acknowledged_ns();
  return c;
}

std::optional<std::uint64_t> max_pairwise_difference(std::span<const std::uint64_t> values) {
  if (values.empty())
    return std::nullopt;
  const auto [low, high] = std::minmax_element(values.begin(), values.end());
  return *high - *low;
}

TimestampSpread timestamp_spread(std::span<const CapturedCamera> cameras) {
  const bool mapped = !cameras.empty() && std::all_of(cameras.begin(), cameras.end(), [](const CapturedCamera &c) {
    return c.device_time.has_value();
  });
  std::vector<std::uint64_t> times;
  for (const auto &c : cameras)
    times.push_back(mapped ? c.device_time->host_ns : c.timestamp_ns);
  return {mapped ? "device_time" : "timestamp_ns", max_pairwise_difference(times)};
}

namespace {

std::string number_or_null(const std::optional<std::uint64_t> &v) { return v ? std::to_string(*v) : "null"; }

} // namespace

std::string manifest_json(const CaptureManifest &m, std::string_view location_key) {
  std::ostringstream out;
  out << "{\n"
      << "  \"trigger_id\": " << m.trigger_id << ",\n"
      << "  \"at_host_ns\": " << m.at_host_ns << ",\n"
      << "  \"at_utc\": " << json_string(utc_text(m.at_host_ns)) << ",\n"
      << "  \"cameras\": [";
  std::vector<std::uint64_t> arrivals, issued;
  for (std::size_t i = 0; i < m.cameras.size(); ++i) {
    const auto &c = m.cameras[i];
    arrivals.push_back(c.host_timestamp_ns);
    issued.push_back(c.issued_ns);
    out << (i ? ",\n" : "\n") << "    {\"serial\": " << json_string(c.serial)
        << ", \"endpoint\": " << json_string(c.endpoint) << ", " << json_string(std::string(location_key)) << ": " << json_string(c.directory)
        << ",\n     \"frame_id\": " << c.frame_id << ", \"timestamp_ns\": " << c.timestamp_ns
        << ", \"host_timestamp_ns\": " << c.host_timestamp_ns << ",\n     \"device_time\": ";
    if (c.device_time)
      out << "{\"host_ns\": " << c.device_time->host_ns << ", \"uncertainty_ns\": " << c.device_time->uncertainty_ns
          << ", \"source\": " << json_string(c.device_time->source) << "}";
    else
      out << "null";
    out << ",\n     \"trigger\": {\"trigger_id\": " << c.trigger_id << ", \"scheduled_ns\": " << c.scheduled_ns
        << ", \"issued_ns\": " << c.issued_ns << ", \"acknowledged_ns\": " << c.acknowledged_ns << "}}";
  }
  out << (m.cameras.empty() ? "],\n" : "\n  ],\n");
  const auto spread = timestamp_spread(m.cameras);
  out << "  \"timestamp_spread\": {\"basis\": " << json_string(spread.basis)
      << ", \"max_difference_ns\": " << number_or_null(spread.max_difference_ns) << "},\n"
      << "  \"arrival_spread_ns\": " << number_or_null(max_pairwise_difference(arrivals)) << ",\n"
      << "  \"issued_spread_ns\": " << number_or_null(max_pairwise_difference(issued)) << ",\n"
      << "  \"missed\": [";
  for (std::size_t i = 0; i < m.missed.size(); ++i)
    out << (i ? ",\n" : "\n") << "    {\"camera\": " << json_string(m.missed[i].camera)
        << ", \"endpoint\": " << json_string(m.missed[i].endpoint) << ", \"error\": " << json_string(m.missed[i].error)
        << "}";
  out << (m.missed.empty() ? "]\n" : "\n  ]\n") << "}\n";
  return out.str();
}

} // namespace polarctl
