#pragma once
// The live path of the integration tests: polar-fake-camera on loopback and polard
// started on a config, as real processes (child_process.h), with the retries and output
// parsing every such test needs.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "child_process.h"

namespace polar::test {

// A serial unique to this test process: "<prefix><tag><pid>".
std::string unique_serial(const std::string &prefix, const std::string &tag);

// The token after `label` in `text`, up to a comma or whitespace.
std::optional<std::string> word_after(const std::string &text, const std::string &label);

// Starts polar-fake-camera --serial S (320x256 Mono12p at 10 fps unless `extra` says
// otherwise; later options win). Only one fake camera can serve 127.0.0.1:3956, so exit
// status 3 (port taken) is retried for a while. nullptr (and `error`) if it never served.
std::unique_ptr<ChildProcess> start_fake_camera(const std::string &serial, const std::vector<std::string> &extra,
                                                std::string &error);

struct DaemonEndpoints {
  std::string publish, control;
  std::string http; // "http://HOST:PORT" or "https://...", as bound; empty without [http]
};

// Starts polard --config `config` and reads the bound endpoints from its start-up line
// ("publishing on EP, control on EP[, web on URL], ..."). nullptr (and `error`) if that
// line never came.
std::unique_ptr<ChildProcess> start_polard(const std::string &config, DaemonEndpoints &endpoints, std::string &error);

} // namespace polar::test
