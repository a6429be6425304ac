// polard: one polarization camera, from its config file to published Stokes products.
//   polard --config FILE
//   polard --serial S [--config-dir DIR]      (DIR/S.conf, default /etc/polard)
//   polard --camera-worker                    (internal: the camera worker polard starts
//                                              itself, its socket on fd 3; docs/camera-worker.md)
#include <cstring>
#include <iostream>
#include <string>
#include <string_view>

#include "camera/camera_worker.h"
#include "camera/worker_capabilities.h"
#include "config/config_checks.h"
#include "config/daemon_config.h"
#include "core/log.h"
#include "kernels/kernel_set.h"
#include "publish/protobuf_log.h"
#include "security/security_files.h"
#include "service/daemon.h"
#include "web/access_policy.h"

namespace {

constexpr const char *kUsage =
    "usage: polard --config FILE [--check-config [--check-ports]] [--log-level LEVEL]\n"
    "       polard --serial SERIAL [--config-dir DIR] [--check-config [--check-ports]] [--log-level LEVEL]\n"
    "\n"
    "Streams one polarization camera: demosaics its frames and publishes intensity, AoLP\n"
    "and DoLP over ZeroMQ; answers polarctl on the control socket.\n"
    "\n"
    "  --config FILE      run the camera configured in FILE (GLib key-file; see polard.conf.example)\n"
    "  --serial SERIAL    run the camera configured in DIR/SERIAL.conf\n"
    "  --config-dir DIR   directory of per-serial config files (default /etc/polard)\n"
    "  --check-config     validate the config and exit (0 = valid): every check start-up makes\n"
    "                     short of opening the camera (keys and values, serial, endpoint hosts,\n"
    "                     ipc directories, the PFADN model file, [http]'s host, TLS files and token)\n"
    "  --check-ports      with --check-config: also check that the tcp ports are free\n"
    "  --log-level LEVEL  debug | info | warning | error (overrides [log] level)\n"
    "  --version          print the version\n";

int usage_error(const std::string &message) {
  std::cerr << "polard: " << message << "\n" << kUsage;
  return 2;
}

} // namespace

int main(int argc, char **argv) {
  // The camera worker is polard itself, started by polard with its socket on fd 3: it
  // does nothing of the daemon's start-up (docs/camera-worker.md).
  if (argc == 2 && std::string_view(argv[1]) == "--camera-worker")
    return polar::camera::run_camera_worker();
  polar::publish::route_protobuf_log();
  std::string config_file, serial, config_dir = "/etc/polard", log_level;
  bool check_only = false, check_ports = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    auto value = [&](std::string &out) {
      if (i + 1 >= argc)
        return false;
      out = argv[++i];
      return true;
    };
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--version") {
      std::cout << "polard " << POLAR_VERSION << "\n";
      return 0;
    } else if (arg == "--check-config") {
      check_only = true;
    } else if (arg == "--check-ports") {
      check_ports = true;
    } else if (arg == "--config") {
      if (!value(config_file))
        return usage_error("--config needs a FILE");
    } else if (arg == "--serial") {
      if (!value(serial))
        return usage_error("--serial needs a SERIAL");
    } else if (arg == "--config-dir") {
      if (!value(config_dir))
        return usage_error("--config-dir needs a DIR");
    } else if (arg == "--log-level") {
      if (!value(log_level))
        return usage_error("--log-level needs a LEVEL");
    } else {
      return usage_error("unknown argument '" + std::string(arg) + "'");
    }
  }
  if (check_ports && !check_only)
    return usage_error("--check-ports goes with --check-config (at start, polard binds the ports itself)");
  if (config_file.empty() == serial.empty())
    return usage_error("give exactly one of --config FILE or --serial SERIAL");
  if (!serial.empty()) {
    auto path = polar::config_path_for_serial(serial, config_dir);
    if (!path.ok())
      return usage_error(path.message());
    config_file = *path;
  }

  auto config = polar::load_daemon_config(config_file);
  if (!config.ok()) {
    std::cerr << "polard: " << config.message() << "\n";
    return 1;
  }
  if (!serial.empty() && config->camera.serial != serial) {
    std::cerr << "polard: " << config_file << ": [camera] serial = '" << config->camera.serial
              << "' does not match --serial " << serial << "\n";
    return 1;
  }
  // The same checks for --check-config and for a start (config/config_checks.h); a start
  // then binds the ports itself, so only --check-config --check-ports tries them here.
  if (auto checked = polar::check_daemon_environment(*config, {.check_ports = check_ports}); !checked.ok()) {
    std::cerr << "polard: " << checked.message() << "\n";
    return 1;
  }
  // The [security] files (the server's secret key, the authorised keys): parsed and their
  // permissions checked as a start and a reload check them (security/security_files.h).
  if (auto security = polar::security::load_security(config->security); !security.ok()) {
    std::cerr << "polard: " << config_file << ": " << security.message() << "\n";
    return 1;
  }
  // [http]: the token and the certificate with its key loaded as the web server loads them
  // at start (web/access_policy.h), so --check-config also refuses a key GLib cannot read.
  if (config->http.enabled())
    if (auto access = polar::web::AccessPolicy::load(*config); !access.ok()) {
      std::cerr << "polard: " << config_file << ": " << access.message() << "\n";
      return 1;
    }
  // A reduced [demosaic] precision this CPU or build cannot run fails here, for
  // --check-config too, naming why (kernels/kernel_set.h, with_precision); the pipeline's
  // factory refuses it the same way on a reload.
  if (config->demosaic.method == "pfadn" && config->demosaic.precision != polar::kernels::Precision::Fp32)
    if (auto layers = polar::kernels::with_precision(polar::kernels::select_kernel_set(), config->demosaic.precision);
        !layers.ok()) {
      std::cerr << "polard: " << config_file << ": [demosaic] precision = "
                << polar::kernels::precision_name(config->demosaic.precision) << ": " << layers.message() << "\n";
      return 1;
    }
  if (check_only) {
    std::cout << config_file << ": valid\n";
    return 0;
  }
  const std::string level_name = log_level.empty() ? config->log_level : log_level;
  const auto level = polar::parse_log_level(level_name);
  if (!level)
    return usage_error("--log-level '" + level_name + "' is not one of debug, info, warning, error");
  polar::set_log_level(*level);

  // The kernels are chosen once, here, and handed to everything that computes.
  const polar::kernels::KernelSet kernels = polar::kernels::select_kernel_set();
  if (!kernels.override_note.empty())
    polar::log_warning("polard", "kernels: " + kernels.override_note);
  if (config->demosaic.method == "pfadn")
    polar::log_info("polard", "kernels: " + std::string(kernels.tier_name()) + ", PFADN layers in " +
                                  std::string(polar::kernels::precision_name(config->demosaic.precision)));

  // Only the camera worker opens the packet socket CAP_NET_RAW is granted for; polard keeps
  // it for the workers it starts, out of its own effective set (before any thread exists).
  if (auto s = polar::camera::drop_effective_net_raw(); !s.ok())
    polar::log_warning("polard", "capabilities: " + s.message());
  polar::Daemon::block_signals();
  auto daemon = polar::Daemon::create(std::move(*config), kernels);
  if (!daemon.ok()) {
    polar::log_error("polard", daemon.message());
    return 1;
  }
  return (*daemon)->run();
}
