#include "config/daemon_config.h"

#include <algorithm>
#include <gtest/gtest.h>

#include "demosaic/demosaic_factory.h"

namespace polar {
namespace {

TEST(DaemonConfig, MinimalFileGetsDefaults) {
  auto c = parse_daemon_config("[camera]\nserial=ABC123\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->camera.serial, "ABC123");
  EXPECT_EQ(c->camera.buffers, 8);
  EXPECT_EQ(c->demosaic.method, "bilinear");
  EXPECT_EQ(c->queue.drop_policy, DropPolicy::DropOldest);
  EXPECT_EQ(c->publish.endpoints, std::vector<std::string>{"tcp://127.0.0.1:5555"});
  EXPECT_EQ(c->publish.planes, (std::vector<std::string>{"intensity", "aolp", "dolp"}));
  EXPECT_EQ(c->publish.dtype, PlaneDtype::F32);
  EXPECT_EQ(c->control.endpoint, "tcp://127.0.0.1:5556");
  EXPECT_FALSE(c->camera.exposure_us.has_value());
}

TEST(DaemonConfig, FullFileParses) {
  auto c = parse_daemon_config(R"([camera]
serial = 22334455
pixel_format = PolarizeMono12p
exposure_us = 5000
gain_db = 3.5
frame_rate = 20
width = 1224
height = 1024
offset_x = 1
offset_y = 0
reverse_x = true
packet_size = 8972
buffers = 16
[demosaic]
method = pfadn
model = /var/lib/polard/cam.pfadn
threads = 2
tile = 96
queue_depth = 3
drop_policy = newest
[publish]
endpoint = tcp://127.0.0.1:6000, ipc:///run/polard/a
planes = intensity, aolp, dolp, s1, s2, raw
dtype = u16
send_hwm = 2
preview_downscale = 4
[control]
endpoint = tcp://127.0.0.1:6001
[log]
level = debug
)",
                               "full.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(*c->camera.pixel_format, "PolarizeMono12p");
  EXPECT_DOUBLE_EQ(*c->camera.gain_db, 3.5);
  EXPECT_EQ(*c->camera.offset_x, 1);
  EXPECT_TRUE(*c->camera.reverse_x);
  EXPECT_EQ(c->queue.depth, 3);
  EXPECT_EQ(c->queue.drop_policy, DropPolicy::DropNewest);
  EXPECT_EQ(c->publish.endpoints.size(), 2u);
  EXPECT_EQ(c->publish.endpoints[1], "ipc:///run/polard/a");
  EXPECT_EQ(c->publish.planes.size(), 6u);
  EXPECT_EQ(c->publish.dtype, PlaneDtype::U16);
  EXPECT_EQ(c->publish.preview_downscale, 4);
  EXPECT_EQ(c->log_level, "debug");
}

// Settings polard writes at every open: `leave` keeps the camera's own value, as no key does,
// except for the flips, which default to false (a flip a client set must not outlive polard).
TEST(DaemonConfig, CameraSettingsMayLeaveTheCamerasOwnValue) {
  auto defaults = parse_daemon_config("[camera]\nserial = A\n", "defaults.conf");
  ASSERT_TRUE(defaults.ok()) << defaults.message();
  EXPECT_EQ(defaults->camera.reverse_x, false);
  EXPECT_EQ(defaults->camera.reverse_y, false);
  EXPECT_FALSE(defaults->camera.width.has_value());
  EXPECT_FALSE(defaults->camera.pixel_format.has_value());

  auto left = parse_daemon_config("[camera]\nserial = A\nreverse_x = leave\nreverse_y = leave\nwidth = leave\n"
                                  "pixel_format = leave\nexposure_us = leave\ngain_db = leave\n",
                                  "leave.conf");
  ASSERT_TRUE(left.ok()) << left.message();
  EXPECT_FALSE(left->camera.reverse_x.has_value());
  EXPECT_FALSE(left->camera.reverse_y.has_value());
  EXPECT_FALSE(left->camera.width.has_value());
  EXPECT_FALSE(left->camera.pixel_format.has_value());
  EXPECT_FALSE(left->camera.exposure_us.has_value());
  const auto entries = config_entries(*left);
  EXPECT_NE(std::find(entries.begin(), entries.end(), ConfigEntry{"camera", "reverse_x", "leave"}), entries.end());
  EXPECT_NE(std::find(entries.begin(), entries.end(), ConfigEntry{"camera", "reverse_y", "leave"}), entries.end());
  const auto plain = config_entries(*defaults);
  EXPECT_NE(std::find(plain.begin(), plain.end(), ConfigEntry{"camera", "reverse_x", "false"}), plain.end());

  for (const auto &[text, expected] : std::vector<std::pair<std::string, std::string>>{
           {"reverse_x = maybe", "expected true or false, or leave (the camera's own setting)"},
           {"gain_db = loud", "expected a decimal number in [-20, 60], or leave (the camera's own setting)"},
           {"width = Leave", "expected a decimal integer in [2, 65536], or leave"},
           {"pixel_format = RGB8", ", or leave (the camera's own setting)"}}) {
    auto bad = parse_daemon_config("[camera]\nserial = A\n" + text + "\n", "bad.conf");
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_NE(bad.message().find(expected), std::string::npos) << bad.message();
  }
}

struct BadCase {
  const char *text;
  const char *expected;
};

TEST(DaemonConfig, BadFilesNameKeyValueAndAccepted) {
  const BadCase cases[] = {
      {"[camera]\n", "[camera] serial is required"},
      {"[camera]\nserial=A\nfoo=1\n", "unknown key 'foo' in [camera]; accepted keys:"},
      {"[camera]\nserial=A\n[cmaera]\n", "unknown group [cmaera]; accepted groups: camera, confidence, control"},
      {"[camera]\nserial=A\nbuffers=1\n", "[camera] buffers = '1' is invalid: expected a decimal integer in [2, 256]"},
      {"[camera]\nserial=A\n[confidence]\nsaturation=1.5\n", "[confidence] saturation = '1.5' is invalid"},
      {"[camera]\nserial=A\n[confidence]\nfull_well_electrons=0\n", "[confidence] full_well_electrons = '0'"},
      {"[camera]\nserial=A\n[publish]\nplanes=validity,sigma\n", "validity, aolp_sigma"},
      {"[camera]\nserial=A\nbuffers=eight\n", "buffers = 'eight'"},
      {"[camera]\nserial=A\nexposure_us=nan\n", "exposure_us = 'nan'"},
      {"[camera]\nserial=A\nwidth=1225\n", "an even number"},
      {"[camera]\nserial=A\npixel_format=RGB8\n", "pixel_format: "},
      {"[camera]\nserial=A\nreverse_x=maybe\n", "true or false"},
      {"[camera]\nserial=A\npacket_size=100\n", "576..65535"},
      {"[camera]\nserial=A\n[demosaic]\nmethod=magic\n", "method = 'magic' is invalid: expected one of pfadn, superpixel, bilinear, bicubic, ic"},
      {"[camera]\nserial=A\n[demosaic]\ndrop_policy=random\n", "one of oldest, newest"},
      {"[camera]\nserial=A\n[demosaic]\ntile=30\n", "[32, 1024]"},
      {"[camera]\nserial=A\n[publish]\nplanes=intensity,colour\n", "planes = 'colour'"},
      {"[camera]\nserial=A\n[publish]\nplanes=aolp,aolp\n", "each plane at most once"},
      {"[camera]\nserial=A\n[publish]\ndtype=f64\n", "one of f32, u16, u8"},
      {"[camera]\nserial=A\n[publish]\nendpoint=http://x\n", "endpoint = 'http://x'"},
      {"[camera]\nserial=A\n[publish]\npreview_downscale=3\n", "0 (off), 2, 4 or 8"},
      {"[camera]\nserial=A\n[control]\nendpoint=tcp://127.0.0.1:5555\n", "different from [publish] endpoint"},
      {"[camera]\nserial=A\n[log]\nlevel=loud\n", "one of debug, info"},
      {"this is not a key file", "not a valid key-file"},
      // issue 22: serial characters, endpoint syntax, numbers, NUL bytes, duplicates
      {"[camera]\nserial=a/b\n", "[camera] serial = 'a/b' is invalid: expected 1-64 characters of ASCII letters"},
      {"[camera]\nserial=.hidden\n", "[camera] serial = '.hidden' is invalid"},
      {"[camera]\nserial=x y\n", "[camera] serial = 'x y' is invalid"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://nohost:abc\n",
       "[publish] endpoint = 'tcp://nohost:abc' is invalid: expected a ZeroMQ endpoint such as tcp://127.0.0.1:5555 or "
       "ipc:///run/polard/x (port 'abc' is not a decimal number in [0, 65535] or '*')"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://127.0.0.1:5abc\n", "port '5abc' is not a decimal number"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://127.0.0.1:70000\n", "port '70000' is not a decimal number"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://127.0.0.1\n", "(no port: expected tcp://HOST:PORT)"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://:5\n", "(no host: expected tcp://HOST:PORT"},
      {"[camera]\nserial=A\n[publish]\nendpoint=tcp://[::1]:5\n", "IPv6 addresses are not supported"},
      {"[camera]\nserial=A\n[publish]\nendpoint=ipc://\n", "(no path: expected ipc://PATH"},
      {"[camera]\nserial=A\n[control]\nendpoint=tcp://127.0.0.1:x\n",
       "[control] endpoint = 'tcp://127.0.0.1:x' is invalid: expected a ZeroMQ endpoint such as tcp://127.0.0.1:5556 "
       "(port 'x' is not"},
      {"[camera]\nserial=A\nframe_rate=0x10\n",
       "[camera] frame_rate = '0x10' is invalid: expected a decimal number in [0.01, 1000]"},
      {"[camera]\nserial=A\nframe_rate=10fps\n", "[camera] frame_rate = '10fps' is invalid: expected a decimal number"},
      {"[camera]\nserial=A\nexposure_us=+5000\n", "[camera] exposure_us = '+5000' is invalid"},
      {"[camera]\nserial=A\nexposure_us=inf\n", "[camera] exposure_us = 'inf' is invalid"},
      {"[camera]\nserial=A\nbuffers=0x10\n", "[camera] buffers = '0x10' is invalid: expected a decimal integer in [2, 256]"},
      {"[camera]\nserial=A\nbuffers=16 buffers\n", "[camera] buffers = '16 buffers' is invalid"},
      {"[camera]\nserial=A\n[demosaic]\nthreads=2.5\n", "[demosaic] threads = '2.5' is invalid"},
      {"[camera]\nserial=A\nserial=B\n",
       "line 3: duplicate key 'serial' in [camera] (first at line 2); each key at most once"},
      {"[camera]\nserial=A\n  gain_db = 1\n#c\ngain_db=2\n", "line 5: duplicate key 'gain_db' in [camera] (first at line 3)"},
      {"[camera]\nserial=A\n[log]\nlevel=info\n[camera]\nbuffers=4\n",
       "line 5: duplicate group [camera] (first at line 1); each group at most once"},
      {"[camera]\r\nserial=A\r\n[camera]\r\n", "line 3: duplicate group [camera]"},
  };
  for (const auto &c : cases) {
    auto r = parse_daemon_config(c.text, "bad.conf");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.message().find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.message();
    EXPECT_EQ(r.message().rfind("bad.conf", 0), 0u) << r.message();
  }
}

TEST(DaemonConfig, NulBytesAreErrorsNamingTheKey) {
  using namespace std::string_literals;
  struct Case {
    std::string text, expected;
  } cases[] = {
      {"[camera]\nserial = AB\0CD\n"s,
       "bad.conf: line 2: a NUL byte in the value of [camera] serial; a config file is text without NUL bytes"},
      {"[camera]\nserial = A\n[publish]\nendpoint = tcp://127.0.0.1:1\0\n"s,
       "bad.conf: line 4: a NUL byte in the value of [publish] endpoint"},
      {"[camera]\nserial = A\n#\0\n"s, "bad.conf: line 3: a NUL byte in [camera]"},
      {"\0[camera]\nserial = A\n"s, "bad.conf: line 1: a NUL byte; a config file is text"},
  };
  for (const auto &c : cases) {
    auto r = parse_daemon_config(c.text, "bad.conf");
    ASSERT_FALSE(r.ok()) << c.expected;
    EXPECT_NE(r.message().find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.message();
  }
}

TEST(DaemonConfig, ValidSerialsEndpointsAndNumbersStayValid) {
  auto c = parse_daemon_config("[camera]\nserial = Cam_01.A-2\nexposure_us = 1e4\ngain_db = -1.5\nframe_rate = .5\n"
                               "buffers = 08\n[publish]\nendpoint = tcp://*:*, tcp://127.0.0.1:0, tcp://lo:6000, "
                               "ipc://*, ipc://@polar, inproc://x\n[control]\nendpoint = ipc:///tmp/polar-ctl\n"
                               "# serial = again, in a comment\n[log]\n#level = debug\nlevel = info\n",
                               "ok.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->camera.serial, "Cam_01.A-2");
  EXPECT_DOUBLE_EQ(*c->camera.exposure_us, 1e4);
  EXPECT_DOUBLE_EQ(*c->camera.frame_rate, 0.5);
  EXPECT_EQ(c->camera.buffers, 8);
  EXPECT_EQ(c->publish.endpoints.size(), 6u);
  EXPECT_TRUE(valid_serial("22334455"));
  EXPECT_FALSE(valid_serial(std::string(65, 'a')));
  EXPECT_TRUE(valid_serial(std::string(64, 'a')));
}

TEST(DaemonConfig, EveryDemosaicMethodIsAccepted) {
  for (const auto &m : demosaic_methods()) {
    auto c = parse_daemon_config("[camera]\nserial=A\n[demosaic]\nmethod=" + m + "\n", "t.conf");
    ASSERT_TRUE(c.ok()) << m << ": " << c.message();
    EXPECT_EQ(c->demosaic.method, m);
  }
}

TEST(DaemonConfig, SerialPathRejectsTraversal) {
  auto ok = config_path_for_serial("22334455", "/etc/polard");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, "/etc/polard/22334455.conf");
  for (const char *bad : {"", "../etc/passwd", "a/b", ".hidden", "x y"})
    EXPECT_FALSE(config_path_for_serial(bad).ok()) << bad;
}

TEST(DaemonConfig, MissingFileIsAnError) {
  auto r = load_daemon_config("/nonexistent/polard.conf");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("/nonexistent/polard.conf"), std::string::npos);
}

} // namespace
} // namespace polar

namespace polar {
namespace {

// The documented example and the demo config must stay valid as keys evolve.
TEST(DaemonConfig, ShippedConfigsParse) {
  for (const char *name : {"/config/polard.conf.example", "/config/demo.conf"}) {
    auto c = load_daemon_config(std::string(POLAR_SOURCE_DIR) + name);
    EXPECT_TRUE(c.ok()) << name << ": " << c.message();
  }
}

} // namespace
} // namespace polar

namespace polar {
namespace {

TEST(DaemonConfig, EntriesListEffectiveKeysSorted) {
  auto c = parse_daemon_config("[camera]\nserial=A\ngain_db=2.5\n[publish]\nplanes=aolp,dolp\n", "t.conf");
  ASSERT_TRUE(c.ok());
  const auto entries = config_entries(*c);
  auto find = [&](const std::string &section, const std::string &key) -> std::string {
    for (const auto &e : entries)
      if (e.section == section && e.key == key)
        return e.value;
    return "<absent>";
  };
  EXPECT_EQ(find("camera", "gain_db"), "2.5");
  EXPECT_EQ(find("camera", "exposure_us"), "<absent>");
  EXPECT_EQ(find("publish", "planes"), "aolp, dolp");
  EXPECT_EQ(find("demosaic", "drop_policy"), "oldest");
  EXPECT_TRUE(std::is_sorted(entries.begin(), entries.end(), [](const auto &a, const auto &b) {
    return a.section != b.section ? a.section < b.section : a.key < b.key;
  }));
  // Every entry's key is accepted by the parser: a round trip gives the same entries.
  std::string text;
  std::string section;
  for (const auto &e : entries) {
    if (e.section != section)
      text += "[" + (section = e.section) + "]\n";
    text += e.key + "=" + e.value + "\n";
  }
  auto again = parse_daemon_config(text, "roundtrip.conf");
  ASSERT_TRUE(again.ok()) << again.message() << "\n" << text;
  EXPECT_EQ(config_entries(*again), entries);
}

// Issue 17: [camera] trigger and its keys; a line, an edge or a delay for a mode that has none
// is an error, not silently ignored.
TEST(DaemonConfigTrigger, ModesKeysAndBadValues) {
  auto free = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(free.ok()) << free.message();
  EXPECT_EQ(free->camera.trigger.mode, TriggerMode::Free);
  EXPECT_FALSE(free->camera.trigger.delay_given);

  auto soft = parse_daemon_config("[camera]\nserial=A\ntrigger = software\ntrigger_delay_us = 250\n", "t.conf");
  ASSERT_TRUE(soft.ok()) << soft.message();
  EXPECT_EQ(soft->camera.trigger.mode, TriggerMode::Software);
  EXPECT_EQ(soft->camera.trigger.delay_us, 250.0);
  EXPECT_TRUE(soft->camera.trigger.delay_given);

  auto hard = parse_daemon_config(
      "[camera]\nserial=A\ntrigger=hardware\ntrigger_source=Line3\ntrigger_activation=FallingEdge\n", "t.conf");
  ASSERT_TRUE(hard.ok()) << hard.message();
  EXPECT_EQ(hard->camera.trigger.mode, TriggerMode::Hardware);
  EXPECT_EQ(hard->camera.trigger.line, "Line3");
  EXPECT_EQ(hard->camera.trigger.activation, "FallingEdge");
  EXPECT_STREQ(trigger_mode_name(hard->camera.trigger.mode), "hardware");
  bool listed = false;
  for (const auto &e : config_entries(*hard))
    listed |= e.section == "camera" && e.key == "trigger_source" && e.value == "Line3";
  EXPECT_TRUE(listed) << "the effective trigger line is in the status' config entries";

  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"trigger = sometimes", "[camera] trigger = 'sometimes' is invalid: expected one of free, software, hardware"},
      {"trigger_source = Line1", "[camera] trigger_source applies to trigger = hardware only; trigger is free"},
      {"trigger = software\ntrigger_activation = RisingEdge",
       "[camera] trigger_activation applies to trigger = hardware only; trigger is software"},
      {"trigger_delay_us = 5", "[camera] trigger_delay_us applies to trigger = software or hardware only"},
      {"trigger = hardware\ntrigger_source = Line4", "trigger_source = 'Line4' is invalid: expected one of Line0, "
                                                      "Line1, Line2, Line3"},
      {"trigger = hardware\ntrigger_activation = Sideways", "expected one of RisingEdge, FallingEdge, AnyEdge"},
      {"trigger = hardware\ntrigger_delay_us = -1", "trigger_delay_us = '-1' is invalid: expected a decimal number"},
      {"trigger = software\ntrigger_delay_us = 2e7", "trigger_delay_us = '2e7' is invalid"},
  };
  for (const auto &c : cases) {
    auto r = parse_daemon_config("[camera]\nserial=A\n" + c.text + "\n", "bad.conf");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.message().find(c.expect), std::string::npos) << c.text << "\n" << r.message();
  }
}

TEST(DaemonConfigPtp, LeaveByDefaultOnOffAndTheTimescale) {
  auto c = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(c.ok());
  EXPECT_FALSE(c->camera.ptp.enable.has_value()) << "leave the camera's PtpEnable";
  EXPECT_TRUE(c->camera.ptp.tai);
  c = parse_daemon_config("[camera]\nserial=A\nptp = on\nptp_timescale = utc\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->camera.ptp.enable, true);
  EXPECT_FALSE(c->camera.ptp.tai);
  c = parse_daemon_config("[camera]\nserial=A\nptp = off\n", "t.conf");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->camera.ptp.enable, false);
  for (const auto &[text, expect] :
       {std::pair("ptp = yes", "[camera] ptp = 'yes' is invalid: expected one of on, off, leave"),
        std::pair("ptp_timescale = gps", "[camera] ptp_timescale = 'gps' is invalid: expected one of tai, utc")}) {
    auto r = parse_daemon_config(std::string("[camera]\nserial=A\n") + text + "\n", "bad.conf");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.message().find(expect), std::string::npos) << r.message();
  }
}

// Issue 19: [record], the daemon-side recorder's keys; each bad value names key, value and
// what is accepted.
TEST(DaemonConfigRecord, KeysDefaultsAndBadValues) {
  auto c = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->record.directory, "");
  EXPECT_EQ(c->record.queue_frames, 32);
  EXPECT_EQ(c->record.compression, "none");

  c = parse_daemon_config("[camera]\nserial=A\n[record]\ndirectory = /srv/rec\nqueue_frames = 256\n"
                          "compression = shuffle-deflate\n",
                          "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->record.directory, "/srv/rec");
  EXPECT_EQ(c->record.queue_frames, 256);
  EXPECT_EQ(c->record.compression, "shuffle-deflate:1") << "kept in the form recordings name it";

  const BadCase cases[] = {
      {"[camera]\nserial=A\n[record]\ndirectory = rec\n",
       "t.conf: [record] directory = 'rec' is invalid: expected an absolute directory path"},
      {"[camera]\nserial=A\n[record]\ndirectory = ../x\n", "[record] directory = '../x' is invalid"},
      {"[camera]\nserial=A\n[record]\nqueue_frames = 0\n",
       "[record] queue_frames = '0' is invalid: expected a decimal integer in [1, 256]"},
      {"[camera]\nserial=A\n[record]\nqueue_frames = 257\n", "[record] queue_frames = '257' is invalid"},
      {"[camera]\nserial=A\n[record]\nqueue_frames = 0x10\n", "[record] queue_frames = '0x10' is invalid"},
      {"[camera]\nserial=A\n[record]\ncompression = zstd\n",
       "[record] compression = 'zstd' is invalid: expected one of none, deflate, deflate:N, shuffle-deflate, "
       "shuffle-deflate:N (N 1..9)"},
      {"[camera]\nserial=A\n[record]\ncompression = deflate:10\n", "[record] compression = 'deflate:10' is invalid"},
      {"[camera]\nserial=A\n[record]\nfile = x.h5\n", "unknown key 'file' in [record]; accepted keys: compression, "
                                                         "directory, queue_frames"},
  };
  for (const auto &bad : cases) {
    auto r = parse_daemon_config(bad.text, "t.conf");
    ASSERT_FALSE(r.ok()) << bad.text;
    EXPECT_NE(r.message().find(bad.expected), std::string::npos) << "expected '" << bad.expected << "' in: " << r.message();
  }
}

TEST(DaemonConfigRecord, EntriesListTheRecordKeysAndRoundTrip) {
  auto c = parse_daemon_config("[camera]\nserial=A\n[record]\ndirectory=/srv/rec\ncompression=deflate:4\n", "t.conf");
  ASSERT_TRUE(c.ok()) << c.message();
  std::string text, section;
  int record_keys = 0;
  for (const auto &e : config_entries(*c)) {
    record_keys += e.section == "record";
    if (e.section != section)
      text += "[" + (section = e.section) + "]\n";
    text += e.key + "=" + e.value + "\n";
  }
  EXPECT_EQ(record_keys, 3);
  auto again = parse_daemon_config(text, "roundtrip.conf");
  ASSERT_TRUE(again.ok()) << again.message() << "\n" << text;
  EXPECT_EQ(again->record.directory, "/srv/rec");
  EXPECT_EQ(again->record.compression, "deflate:4");
  // Unset, the directory is not listed (like the [security] files).
  c = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(c.ok());
  for (const auto &e : config_entries(*c))
    EXPECT_FALSE(e.section == "record" && e.key == "directory");
}

} // namespace
} // namespace polar

// Issue 15: the [security] group and which endpoints other machines can reach.
namespace polar {
namespace {

TEST(DaemonConfigSecurity, TheGroupIsReadAndItsTwoFilesGoTogether) {
  auto off = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(off.ok()) << off.message();
  EXPECT_FALSE(off->security.curve());
  EXPECT_FALSE(off->security.allow_insecure_remote);

  auto on = parse_daemon_config("[camera]\nserial=A\n[security]\nserver_secret_key = /etc/polard/keys/server.key_secret\n"
                                "authorized_keys = /etc/polard/authorized_keys\nallow_insecure_remote = false\n",
                                "t.conf");
  ASSERT_TRUE(on.ok()) << on.message();
  EXPECT_TRUE(on->security.curve());
  EXPECT_EQ(on->security.server_secret_key, "/etc/polard/keys/server.key_secret");
  EXPECT_EQ(on->security.authorized_keys, "/etc/polard/authorized_keys");

  const struct {
    std::string text, expected;
  } cases[] = {
      {"[security]\nserver_secret_key = /k.key_secret\n",
       "t.conf: [security] server_secret_key is set without authorized_keys: set both [security] server_secret_key "
       "(the server's .key_secret file) and [security] authorized_keys (the client keys it accepts) to turn CURVE "
       "on, or neither"},
      {"[security]\nauthorized_keys = /etc/polard/authorized_keys\n",
       "t.conf: [security] authorized_keys is set without server_secret_key: set both"},
      {"[security]\nallow_insecure_remote = maybe\n",
       "t.conf: [security] allow_insecure_remote = 'maybe' is invalid: expected true or false"},
      {"[security]\ncurve = on\n",
       "t.conf: unknown key 'curve' in [security]; accepted keys: allow_insecure_remote, authorized_keys, "
       "server_secret_key"},
  };
  for (const auto &c : cases) {
    auto r = parse_daemon_config("[camera]\nserial=A\n" + c.text, "t.conf");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.message().find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.message();
  }
}

TEST(DaemonConfigSecurity, LoopbackEndpointsAreTheOnesOnlyThisMachineReaches) {
  const struct {
    const char *endpoint;
    bool loopback;
  } cases[] = {
      {"tcp://127.0.0.1:5555", true}, {"tcp://127.0.0.1:*", true},  {"tcp://127.255.3.4:1", true},
      {"tcp://127.1:5", true},        {"tcp://localhost:5", true},  {"tcp://[::1]:5", true},
      {"tcp://::1:5", true},          {"tcp://lo:*", true},         {"ipc:///run/polard/pub", true},
      {"ipc://@polar", true},         {"ipc://*", true},            {"inproc://frames", true},
      {"tcp://*:5555", false},        {"tcp://0.0.0.0:5555", false}, {"tcp://192.168.1.20:5555", false},
      {"tcp://eth0:5555", false},     {"tcp://128.0.0.1:5", false}, {"tcp://1270.0.0.1:5", false},
      {"tcp://127.0.0.1.5:5", false}, {"tcp://[::]:5", false},      {"tcp://camera-pc:5", false},
      {"tcp://lo0:5", false},         {"tcp://:5", false},          {"udp://127.0.0.1:5", false},
      {"pgm://127.0.0.1;239.192.1.1:5", false}, {"", false},
  };
  for (const auto &c : cases)
    EXPECT_EQ(endpoint_is_loopback(c.endpoint), c.loopback) << c.endpoint;
}

TEST(DaemonConfigSecurity, InsecureRemoteIsTheFlagInEffectWithARemoteEndpoint) {
  auto parsed = [](const std::string &text) {
    auto r = parse_daemon_config("[camera]\nserial=A\n" + text, "t.conf");
    EXPECT_TRUE(r.ok()) << r.message();
    return r.ok() ? *r : DaemonConfig{};
  };
  const auto local = parsed("[security]\nallow_insecure_remote = true\n");
  EXPECT_FALSE(first_remote_endpoint(local));
  EXPECT_FALSE(insecure_remote(local)) << "the flag alone, every endpoint local";
  const auto remote = parsed("[publish]\nendpoint = ipc:///tmp/p, tcp://*:5555\n[security]\nallow_insecure_remote = yes\n");
  ASSERT_TRUE(first_remote_endpoint(remote));
  EXPECT_EQ(*first_remote_endpoint(remote), std::make_pair(std::string("publish"), std::string("tcp://*:5555")));
  EXPECT_TRUE(insecure_remote(remote));
  const auto control = parsed("[control]\nendpoint = tcp://0.0.0.0:5556\n");
  EXPECT_EQ(first_remote_endpoint(control)->first, "control");
  EXPECT_FALSE(insecure_remote(control)) << "without the flag it is refused, not insecure (config_checks)";
  const auto curve = parsed("[control]\nendpoint = tcp://0.0.0.0:5556\n[security]\nallow_insecure_remote = true\n"
                            "server_secret_key = /k.key_secret\nauthorized_keys = /a\n");
  EXPECT_FALSE(insecure_remote(curve)) << "CURVE on: authenticated";
}

TEST(DaemonConfigSecurity, EntriesListTheSecurityKeysWhenSet) {
  auto on = parse_daemon_config("[camera]\nserial=A\n[security]\nserver_secret_key = /k.key_secret\n"
                                "authorized_keys = /a\n",
                                "t.conf");
  ASSERT_TRUE(on.ok()) << on.message();
  const auto entries = config_entries(*on);
  EXPECT_NE(std::find(entries.begin(), entries.end(), ConfigEntry{"security", "server_secret_key", "/k.key_secret"}),
            entries.end());
  EXPECT_NE(std::find(entries.begin(), entries.end(), ConfigEntry{"security", "authorized_keys", "/a"}), entries.end());
  EXPECT_NE(std::find(entries.begin(), entries.end(), ConfigEntry{"security", "allow_insecure_remote", "false"}),
            entries.end());
  auto off = parse_daemon_config("[camera]\nserial=A\n", "t.conf");
  ASSERT_TRUE(off.ok());
  for (const auto &e : config_entries(*off))
    EXPECT_FALSE(e.section == "security" && e.key != "allow_insecure_remote") << e.key;
}

} // namespace
} // namespace polar
