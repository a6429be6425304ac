// Config files: arbitrary text through parse_daemon_config(), the parser and value checks
// that polard's start, --check-config and a reload run on /etc/polard/<serial>.conf
// (config/daemon_config.h). check_daemon_environment() is left out on purpose: it resolves
// hosts, looks at directories and loads the model file, none of which is the input's. An
// accepted config must be one the daemon can use as the header promises.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "config/daemon_config.h"
#include "recording/recording_file.h"

namespace {

void require(bool condition) {
  if (!condition)
    std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::string text(reinterpret_cast<const char *>(data), size);
  auto config = polar::parse_daemon_config(text, "fuzz.conf");
  if (!config.ok()) {
    require(!config.message().empty());
    return 0;
  }
  require(polar::valid_serial(config->camera.serial));
  require(polar::config_path_for_serial(config->camera.serial, "/etc/polard").ok());
  require(!config->publish.endpoints.empty());
  require(config->control.max_request_bytes > 0);
  require(config->queue.depth > 0);
  // [record]: where polard may write recordings, and how far its writer may lag.
  require(config->record.directory.empty() || config->record.directory.front() == '/');
  require(config->record.queue_frames >= 1 && config->record.queue_frames <= 256);
  require(polar::recording::Compression::parse(config->record.compression).ok());
  // [http]: a HOST:PORT endpoint, TLS files set together, the values in their ranges.
  const auto &http = config->http;
  require(http.endpoint.empty() || http.endpoint.rfind(':') != std::string::npos);
  require(http.tls_certificate.empty() == http.tls_key.empty());
  require(http.enabled() || (http.tls_certificate.empty() && http.token_file.empty()));
  require(http.max_viewers >= 1 && http.max_viewers <= 256);
  require(http.view_fps >= 0.1 && http.view_fps <= 60);
  require(http.jpeg_quality >= 10 && http.jpeg_quality <= 100);
  require(http.stall_timeout_s >= 1 && http.stall_timeout_s <= 300);
  // The listing status shows and a reload diffs: every key once, sorted.
  const auto entries = polar::config_entries(*config);
  for (std::size_t i = 1; i < entries.size(); ++i)
    require(entries[i - 1].section < entries[i].section ||
            (entries[i - 1].section == entries[i].section && entries[i - 1].key < entries[i].key));
  return 0;
}
