// Issue 22, part 4: config files are regular files read without blocking, unreadable ones
// say why; check_daemon_environment() (start-up and --check-config alike) refuses hosts
// that are not this machine's, ipc paths in missing directories, missing or broken model
// files and, when asked, ports in use.
#include "config/config_checks.h"

#include <arpa/inet.h>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "config/daemon_config.h"

namespace polar {
namespace {

namespace fs = std::filesystem;

class ConfigChecks : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-config-checks-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, ec);
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string &name, const std::string &text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  static DaemonConfig parsed(const std::string &text) {
    auto c = parse_daemon_config(text, "t.conf");
    EXPECT_TRUE(c.ok()) << c.message();
    return c.ok() ? *c : DaemonConfig{};
  }
  static void expect_error(const Status &s, const std::string &expected) {
    ASSERT_FALSE(s.ok()) << "expected an error with '" << expected << "'";
    EXPECT_NE(s.message().find(expected), std::string::npos) << "expected '" << expected << "' in: " << s.message();
  }
  fs::path dir_;
};

TEST_F(ConfigChecks, ADirectoryIsNotAConfigFile) {
  fs::create_directories(dir_ / "d.conf");
  auto r = load_daemon_config((dir_ / "d.conf").string());
  expect_error(r.status(), "config file '" + (dir_ / "d.conf").string() + "' is a directory; accepted: a regular file");
  EXPECT_EQ(r.message().find("serial is required"), std::string::npos) << r.message();
}

TEST_F(ConfigChecks, AFifoIsRefusedWithoutWaitingForAWriter) {
  const std::string fifo = (dir_ / "f.conf").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // A blocking open would wait forever here (no writer); the test would time out.
  auto r = load_daemon_config(fifo);
  expect_error(r.status(), "config file '" + fifo + "' is a FIFO; accepted: a regular file");
}

TEST_F(ConfigChecks, ADeviceIsRefused) {
  expect_error(read_config_file("/dev/null").status(), "config file '/dev/null' is a character device");
}

TEST_F(ConfigChecks, AnUnreadableFileSaysWhy) {
  expect_error(load_daemon_config((dir_ / "missing.conf").string()).status(),
               "cannot open config file '" + (dir_ / "missing.conf").string() + "': No such file or directory");
  const std::string file = write("x.conf", "[camera]\nserial = A\n");
  expect_error(load_daemon_config(file + "/y.conf").status(), "': Not a directory");
  ::chmod(file.c_str(), 0);
  // As root the mode does not stop us: check it as an unprivileged user in a child.
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0))
      ::_exit(3);
    auto r = load_daemon_config(file);
    const std::string m = r.ok() ? "ok" : r.message();
    (void)!::write(pipefd[1], m.data(), m.size());
    ::_exit(0);
  }
  ::close(pipefd[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = ::read(pipefd[0], buffer, sizeof buffer)) > 0;)
    message.append(buffer, std::size_t(n));
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child could not drop privileges";
  EXPECT_EQ(message, "cannot open config file '" + file + "': Permission denied");
}

TEST_F(ConfigChecks, ARegularFileIsRead) {
  auto r = load_daemon_config(write("ok.conf", "[camera]\nserial = A\n"));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->camera.serial, "A");
  expect_error(load_daemon_config(write("big.conf", std::string((1 << 20) + 1, '#'))).status(), "is larger than the limit of 1048576 bytes");
}

TEST_F(ConfigChecks, HostsMustBeThisMachines) {
  const struct {
    std::string endpoint, expected;
  } cases[] = {
      {"tcp://nohost:5", "t.conf: [publish] endpoint = 'tcp://nohost:5': host 'nohost' is neither '*', an IPv4 "
                         "address nor a network interface of this host"},
      {"tcp://999.1.1.1:5", "t.conf: [publish] endpoint = 'tcp://999.1.1.1:5': host '999.1.1.1' is neither"},
      {"tcp://localhost:5", "ZeroMQ does not look host names up when binding (for localhost use 127.0.0.1)"},
      {"tcp://192.0.2.77:5", "cannot bind address 192.0.2.77: Cannot assign requested address (not an address of "
                             "this host)"},
  };
  for (const auto &c : cases) {
    SCOPED_TRACE(c.endpoint);
    expect_error(check_daemon_environment(parsed("[camera]\nserial = A\n[publish]\nendpoint = tcp://127.0.0.1:*, " +
                                                 c.endpoint + "\n")),
                 c.expected);
  }
  expect_error(check_daemon_environment(parsed("[camera]\nserial = A\n[control]\nendpoint = tcp://nohost:1\n")),
               "t.conf: [control] endpoint = 'tcp://nohost:1': host 'nohost'");
  // '*' and 0.0.0.0 are reachable from other machines: without CURVE only with
  // allow_insecure_remote (the rule itself: RemoteEndpointsNeedCurveOrTheInsecureFlag).
  for (const char *good : {"tcp://*:*", "tcp://127.0.0.1:*", "tcp://127.1:*", "tcp://0.0.0.0:0", "tcp://lo:*"})
    EXPECT_TRUE(check_daemon_environment(parsed(std::string("[camera]\nserial = A\n[publish]\nendpoint = ") + good +
                                                "\n[control]\nendpoint = tcp://127.0.0.1:*\n"
                                                "[security]\nallow_insecure_remote = true\n"))
                    .ok())
        << good;
}

// Issue 15: an endpoint other machines can reach is served with CURVE or, on purpose,
// with allow_insecure_remote; the refusal says what it exposes and both ways out.
TEST_F(ConfigChecks, RemoteEndpointsNeedCurveOrTheInsecureFlag) {
  const std::string base = "[camera]\nserial = A\n";
  expect_error(check_daemon_environment(parsed(base + "[publish]\nendpoint = tcp://127.0.0.1:*, tcp://*:5555\n")),
               "t.conf: [publish] endpoint=tcp://*:5555 can be reached from other machines and [security] "
               "server_secret_key is not set: anyone there could read every frame (and, on [control], change the "
               "camera). Generate keys with `polarctl keygen /etc/polard/keys/server`, set [security] "
               "server_secret_key and authorized_keys (README, 'Remote access'), or set [security] "
               "allow_insecure_remote = true to serve without authentication.");
  expect_error(check_daemon_environment(parsed(base + "[control]\nendpoint = tcp://0.0.0.0:*\n")),
               "t.conf: [control] endpoint=tcp://0.0.0.0:* can be reached from other machines");
  EXPECT_EQ(check_remote_access(parsed(base + "[control]\nendpoint = tcp://0.0.0.0:*\n")).message(),
            check_daemon_environment(parsed(base + "[control]\nendpoint = tcp://0.0.0.0:*\n")).message());
  // An interface address of this host is as reachable as '*'.
  expect_error(check_remote_access(parsed(base + "[publish]\nendpoint = tcp://192.0.2.7:5555\n")),
               "[publish] endpoint=tcp://192.0.2.7:5555 can be reached from other machines");
  EXPECT_TRUE(check_daemon_environment(parsed(base + "[publish]\nendpoint = tcp://*:*\n[security]\n"
                                                     "allow_insecure_remote = true\n"))
                  .ok());
  EXPECT_TRUE(check_daemon_environment(parsed(base + "[publish]\nendpoint = tcp://*:*\n[control]\nendpoint = "
                                                     "tcp://*:*\n[security]\nserver_secret_key = /k.key_secret\n"
                                                     "authorized_keys = /a\n"))
                  .ok())
      << "with CURVE (the files are the security layer's to check)";
  EXPECT_TRUE(check_remote_access(parsed(base + "[publish]\nendpoint = ipc://" + (dir_ / "p").string() +
                                         ", tcp://127.0.0.1:*\n[control]\nendpoint = tcp://lo:*\n"))
                  .ok());
}

TEST_F(ConfigChecks, IpcDirectoriesMustExist) {
  const std::string base = "[camera]\nserial = A\n[control]\nendpoint = tcp://127.0.0.1:*\n[publish]\nendpoint = ";
  expect_error(check_daemon_environment(parsed(base + "ipc://" + (dir_ / "no" / "pub.sock").string() + "\n")),
               "[publish] endpoint = 'ipc://" + (dir_ / "no" / "pub.sock").string() + "': directory '" +
                   (dir_ / "no").string() + "': No such file or directory; the socket's directory must exist");
  write("file", "");
  expect_error(check_daemon_environment(parsed(base + "ipc://" + (dir_ / "file" / "pub.sock").string() + "\n")),
               "'" + (dir_ / "file").string() + "' is not a directory");
  expect_error(check_daemon_environment(parsed(base + "ipc:///tmp/" + std::string(120, 'x') + "\n")),
               "a socket path has at most 107");
  EXPECT_TRUE(check_daemon_environment(parsed(base + "ipc://" + (dir_ / "pub.sock").string() + ", ipc://*, ipc://@p\n")).ok());
}

// Issue 19: the daemon-side recorder writes only in [record] directory, so it must be a
// directory polard can write to, checked at start and by --check-config alike.
TEST_F(ConfigChecks, TheRecordDirectoryMustBeAWritableDirectory) {
  const std::string base = "[camera]\nserial = A\n[demosaic]\nmethod = bilinear\n[record]\ndirectory = ";
  EXPECT_TRUE(check_daemon_environment(parsed(base + dir_.string() + "\n")).ok());
  EXPECT_TRUE(check_daemon_environment(parsed("[camera]\nserial = A\n[demosaic]\nmethod = bilinear\n")).ok())
      << "no [record] directory: nothing to check (requests are refused naming the key)";
  expect_error(check_daemon_environment(parsed(base + (dir_ / "missing").string() + "\n")),
               "t.conf: [record] directory = '" + (dir_ / "missing").string() +
                   "': No such file or directory; accepted: an existing directory polard may write to");
  write("plain", "");
  expect_error(check_daemon_environment(parsed(base + (dir_ / "plain").string() + "\n")), "': not a directory");
  if (::geteuid() != 0) { // root writes anywhere
    fs::create_directories(dir_ / "ro");
    fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    expect_error(check_daemon_environment(parsed(base + (dir_ / "ro").string() + "\n")), "': not writable: ");
  }
}

TEST_F(ConfigChecks, ThePfadnModelIsLoadedAndValidated) {
  const std::string base = "[camera]\nserial = A\n[demosaic]\nmethod = pfadn\n";
  expect_error(check_daemon_environment(parsed(base + "model = " + (dir_ / "none.pfadn").string() + "\n")),
               "t.conf: [demosaic] model = '" + (dir_ / "none.pfadn").string() + "': ");
  const std::string junk = write("junk.pfadn", "not a model at all, just text");
  expect_error(check_daemon_environment(parsed(base + "model = " + junk + "\n")),
               "[demosaic] model = '" + junk + "': ");
  EXPECT_TRUE(check_daemon_environment(parsed(base)).ok()) << "the shipped model";
  EXPECT_TRUE(check_daemon_environment(parsed("[camera]\nserial = A\n[demosaic]\nmodel = " + junk + "\n")).ok())
      << "a classical method does not read the model";
}

TEST_F(ConfigChecks, PortsInUseOnlyWhenAsked) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr *>(&sa), sizeof sa), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof sa;
  ::getsockname(fd, reinterpret_cast<sockaddr *>(&sa), &len);
  const std::string port = std::to_string(ntohs(sa.sin_port));
  const DaemonConfig c = parsed("[camera]\nserial = A\n[publish]\nendpoint = tcp://127.0.0.1:" + port +
                                "\n[control]\nendpoint = tcp://127.0.0.1:*\n");
  EXPECT_TRUE(check_daemon_environment(c).ok());
  expect_error(check_daemon_environment(c, {.check_ports = true}),
               "t.conf: [publish] endpoint = 'tcp://127.0.0.1:" + port + "': cannot bind port " + port +
                   ": Address already in use (another process listens on it)");
  ::close(fd);
  EXPECT_TRUE(check_daemon_environment(c, {.check_ports = true}).ok());
}

} // namespace
} // namespace polar
