// Issue 22, part 4: `polard --check-config` runs every check that start-up runs, short of
// the camera, so each config below is refused by the check with the same message a start
// gives; none of them needs a camera (nothing here starts polar-fake-camera).
#include <arpa/inet.h>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "child_process.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::binary;

class CheckConfig : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-check-config-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string &name, const std::string &text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  static test::CommandResult polard(std::vector<std::string> args) {
    args.insert(args.begin(), binary("daemon/polard"));
    return test::run_command(args, 20s);
  }
  // --check-config and a start both refuse `path` with `expected` in the message.
  static void expect_refused(const std::string &path, const std::string &expected) {
    SCOPED_TRACE(path);
    for (const bool check : {true, false}) {
      auto r = check ? polard({"--check-config", "--config", path}) : polard({"--config", path});
      EXPECT_FALSE(r.timed_out) << (check ? "--check-config" : "start") << " hung";
      EXPECT_EQ(r.exit_code, 1) << r.out;
      EXPECT_NE(r.out.find(expected), std::string::npos)
          << (check ? "--check-config" : "start") << ": expected '" << expected << "' in:\n" << r.out;
    }
  }
  fs::path dir_;
};

TEST_F(CheckConfig, RefusesEveryBadConfigOfTheIssueAsStartUpDoes) {
  const struct {
    std::string name, text, expected;
  } cases[] = {
      {"slash", "[camera]\nserial = a/b\n",
       "[camera] serial = 'a/b' is invalid: expected 1-64 characters of ASCII letters, digits, '-', '_' or '.'"},
      {"model", "[camera]\nserial = A\n[demosaic]\nmethod = pfadn\nmodel = /nonexistent/m.pfadn\n",
       "[demosaic] model = '/nonexistent/m.pfadn': "},
      {"nohost", "[camera]\nserial = A\n[publish]\nendpoint = tcp://nohost:abc\n",
       "[publish] endpoint = 'tcp://nohost:abc' is invalid: expected a ZeroMQ endpoint such as tcp://127.0.0.1:5555 "
       "or ipc:///run/polard/x (port 'abc' is not a decimal number in [0, 65535] or '*')"},
      {"nohost-port", "[camera]\nserial = A\n[publish]\nendpoint = tcp://nohost:5\n",
       "[publish] endpoint = 'tcp://nohost:5': host 'nohost' is neither '*', an IPv4 address nor a network interface "
       "of this host"},
      {"badip", "[camera]\nserial = A\n[publish]\nendpoint = tcp://999.1.1.1:5\n",
       "[publish] endpoint = 'tcp://999.1.1.1:5': host '999.1.1.1' is neither '*', an IPv4 address"},
      {"ipc", "[camera]\nserial = A\n[publish]\nendpoint = ipc:///nonexistent-polar/dir/pub\n",
       "[publish] endpoint = 'ipc:///nonexistent-polar/dir/pub': directory '/nonexistent-polar/dir': No such file or "
       "directory; the socket's directory must exist"},
      {"hex", "[camera]\nserial = A\nframe_rate = 0x10\n",
       "[camera] frame_rate = '0x10' is invalid: expected a decimal number in [0.01, 1000]"},
      {"trailing", "[camera]\nserial = A\nbuffers = 8 buffers\n",
       "[camera] buffers = '8 buffers' is invalid: expected a decimal integer in [2, 256]"},
      {"nul", std::string("[camera]\nserial = AB\0CD\n", 24),
       "line 2: a NUL byte in the value of [camera] serial; a config file is text without NUL bytes"},
      {"dupkey", "[camera]\nserial = A\nserial = B\n",
       "line 3: duplicate key 'serial' in [camera] (first at line 2); each key at most once"},
      {"dupgroup", "[camera]\nserial = A\n[publish]\ndtype = u8\n[publish]\ndtype = f32\n",
       "line 5: duplicate group [publish] (first at line 3); each group at most once"},
  };
  for (const auto &c : cases) {
    const std::string path = write(c.name + ".conf", c.text);
    expect_refused(path, path + ": " + c.expected);
  }
}

TEST_F(CheckConfig, RefusesWhatIsNotARegularFileWithoutHanging) {
  fs::create_directories(dir_ / "dir.conf");
  expect_refused((dir_ / "dir.conf").string(),
                 "config file '" + (dir_ / "dir.conf").string() + "' is a directory; accepted: a regular file");
  const std::string fifo = (dir_ / "fifo.conf").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(fifo, "config file '" + fifo + "' is a FIFO; accepted: a regular file");
  // --serial reads DIR/SERIAL.conf the same way.
  ASSERT_EQ(::mkfifo((dir_ / "CAM1.conf").c_str(), 0600), 0);
  auto r = polard({"--check-config", "--serial", "CAM1", "--config-dir", dir_.string()});
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("is a FIFO"), std::string::npos) << r.out;
}

TEST_F(CheckConfig, AnUnreadableFileSaysWhy) {
  const std::string missing = (dir_ / "missing.conf").string();
  expect_refused(missing, "cannot open config file '" + missing + "': No such file or directory");
  const std::string file = write("secret.conf", "[camera]\nserial = A\n");
  ASSERT_EQ(::chmod(file.c_str(), 0), 0);
  std::vector<std::string> args = {binary("daemon/polard"), "--check-config", "--config", file};
  if (::geteuid() == 0) { // root reads any file: ask as nobody
    if (::access("/usr/bin/setpriv", X_OK) != 0)
      GTEST_SKIP() << "running as root without setpriv: cannot test an unreadable file";
    ::chmod(dir_.c_str(), 0755);
    args.insert(args.begin(), {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"});
  }
  auto r = test::run_command(args, 20s);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("cannot open config file '" + file + "': Permission denied"), std::string::npos) << r.out;
}

// A listening TCP socket on 127.0.0.1; its port.
class Listener {
public:
  Listener() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr *>(&sa), sizeof sa) != 0 || ::listen(fd_, 1) != 0)
      return;
    socklen_t len = sizeof sa;
    ::getsockname(fd_, reinterpret_cast<sockaddr *>(&sa), &len);
    port_ = ntohs(sa.sin_port);
  }
  ~Listener() {
    if (fd_ >= 0)
      ::close(fd_);
  }
  int port() const { return port_; }

private:
  int fd_ = -1;
  int port_ = 0;
};

TEST_F(CheckConfig, AnEndpointInUseFailsAtStartNamingItsGroupOnceAndWithCheckPorts) {
  Listener used;
  ASSERT_NE(used.port(), 0);
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(used.port());
  const std::string pub = write("pub.conf", "[camera]\nserial = A\n[publish]\nendpoint = " + endpoint +
                                                "\n[control]\nendpoint = tcp://127.0.0.1:*\n");
  const std::string ctl = write("ctl.conf", "[camera]\nserial = A\n[publish]\nendpoint = tcp://127.0.0.1:*\n"
                                            "[control]\nendpoint = " + endpoint + "\n");
  for (const auto &[path, group] : {std::pair{pub, std::string("[publish]")}, std::pair{ctl, std::string("[control]")}}) {
    SCOPED_TRACE(group);
    auto check = polard({"--check-config", "--config", path});
    EXPECT_EQ(check.exit_code, 0) << "ports are checked only when asked:\n" << check.out;
    auto ports = polard({"--check-config", "--check-ports", "--config", path});
    EXPECT_EQ(ports.exit_code, 1) << ports.out;
    EXPECT_NE(ports.out.find(path + ": " + group + " endpoint = '" + endpoint + "': cannot bind port " +
                             std::to_string(used.port()) + ": Address already in use"),
              std::string::npos)
        << ports.out;
    // A start needs no camera to fail on a bound port: the sockets are bound before the camera opens.
    auto start = polard({"--config", path});
    EXPECT_EQ(start.exit_code, 1) << start.out;
    EXPECT_NE(start.out.find(group + " endpoint=" + endpoint + ": cannot bind: Address already in use"),
              std::string::npos)
        << start.out;
    EXPECT_EQ(start.out.find(group + " " + group), std::string::npos) << "the prefix is doubled:\n" << start.out;
  }
  auto usage = polard({"--check-ports", "--config", pub});
  EXPECT_EQ(usage.exit_code, 2) << usage.out;
  EXPECT_NE(usage.out.find("--check-ports goes with --check-config"), std::string::npos) << usage.out;
}

TEST_F(CheckConfig, ShippedConfigsAndTheDefaultModelPass) {
  for (const char *name : {"/config/polard.conf.example", "/config/demo.conf"}) {
    auto r = polard({"--check-config", "--config", std::string(POLAR_SOURCE_DIR) + name});
    EXPECT_EQ(r.exit_code, 0) << name << ":\n" << r.out;
  }
  const std::string ok = write("ok.conf", "[camera]\nserial = CAM-1_a.b\n[demosaic]\nmethod = pfadn\n"
                                          "[publish]\nendpoint = tcp://127.0.0.1:*, ipc://" +
                                              (dir_ / "pub").string() + "\n[control]\nendpoint = tcp://lo:*\n");
  auto r = polard({"--check-config", "--check-ports", "--config", ok});
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find(ok + ": valid"), std::string::npos) << r.out;
}

} // namespace
} // namespace polar
