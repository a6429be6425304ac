#include "web/metrics_text.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <gtest/gtest.h>
#include <set>
#include <unistd.h>

#include "metrics_parse.h"
#include "metrics_status_example.h"

namespace polar::web {
namespace {

using test::full_status;
using test::parse_metrics;

TEST(MetricsText, EveryLineIsValidAndEveryFamilyAppearsOnce) {
  const auto parsed = parse_metrics(metrics_text(full_status()));
  for (const auto &e : parsed.errors)
    ADD_FAILURE() << e;
  ASSERT_FALSE(parsed.families.empty());
  std::set<std::string> names;
  for (const auto &f : parsed.families) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " has two TYPE lines";
    EXPECT_EQ(f.name.rfind("polard_", 0), 0u) << f.name;
    EXPECT_FALSE(f.help.empty()) << f.name << " has no HELP";
    if (f.type == "counter") {
      EXPECT_TRUE(f.name.ends_with("_total")) << "counter " << f.name;
    } else {
      EXPECT_FALSE(f.name.ends_with("_total")) << f.type << " " << f.name;
    }
  }
}

TEST(MetricsText, EverySampleBelongsToItsFamilyAndNamesTheCamera) {
  const auto parsed = parse_metrics(metrics_text(full_status()));
  std::set<std::string> seen_families;
  std::string previous_family;
  for (const auto &s : parsed.samples) {
    const auto *f = parsed.family(s.family);
    ASSERT_NE(f, nullptr) << s.name << " before any TYPE line";
    if (f->type == "histogram") {
      EXPECT_TRUE(s.name == f->name + "_bucket" || s.name == f->name + "_sum" || s.name == f->name + "_count")
          << s.name << " in histogram " << f->name;
    } else {
      EXPECT_EQ(s.name, f->name);
    }
    EXPECT_EQ(s.labels.count("camera_serial"), 1u) << s.name;
    EXPECT_EQ(s.labels.at("camera_serial"), "SER123") << s.name;
    // A family's samples are together: once another family started, it does not come back.
    if (s.family != previous_family) {
      EXPECT_TRUE(seen_families.insert(s.family).second) << s.family << " is split";
    }
    previous_family = s.family;
  }
}

TEST(MetricsText, CountersCarryTheStatusFigures) {
  const auto m = parse_metrics(metrics_text(full_status()));
  EXPECT_EQ(m.value("polard_frames_received_total"), "1001");
  EXPECT_EQ(m.value("polard_frames_published_total"), "990");
  EXPECT_EQ(m.value("polard_camera_reconnects_total"), "4");
  EXPECT_EQ(m.value("polard_worker_crashes_total"), "11");
  EXPECT_EQ(m.value("polard_worker_restarts_total"), "12");
  EXPECT_EQ(m.value("polard_requests_denied_total"), "203");
  EXPECT_EQ(m.value("polard_handshakes_failed_total"), "204");
  EXPECT_EQ(m.value("polard_handshakes_denied_total", {{"socket", "publish"}}), "201");
  EXPECT_EQ(m.value("polard_handshakes_denied_total", {{"socket", "control"}}), "202");
  EXPECT_EQ(m.value("polard_control_requests_total"), "101");
  EXPECT_EQ(m.value("polard_control_snapshots_total"), "116");
  EXPECT_EQ(m.value("polard_control_reply_held_bytes"), "109");
  EXPECT_EQ(m.value("polard_recording_frames_written_total"), "301");
  EXPECT_EQ(m.value("polard_recording_frames_lost_total"), "302");
  EXPECT_EQ(m.value("polard_recording_written_bytes_total"), "303");
  EXPECT_EQ(m.value("polard_recording_write_median_seconds"), "0.0045");
  EXPECT_EQ(m.value("polard_http_viewers"), "2");
  EXPECT_EQ(m.value("polard_http_viewers_opened_total"), "401");
  EXPECT_EQ(m.value("polard_http_viewers_dropped_slow_total"), "403");
  EXPECT_EQ(m.value("polard_http_requests_total"), "404");
  EXPECT_EQ(m.value("polard_http_response_bytes_total"), "410");
  EXPECT_EQ(m.value("polard_http_snapshots_total"), "411");
}

TEST(MetricsText, LargeCountersAreExact) {
  auto s = full_status();
  s.set_frames_received(18'446'744'073'709'551'615ull); // not representable as a double
  EXPECT_EQ(parse_metrics(metrics_text(s)).value("polard_frames_received_total"), "18446744073709551615");
}

TEST(MetricsText, EveryDropCounterIsACause) {
  const auto status = full_status();
  const auto m = parse_metrics(metrics_text(status));
  const auto *d = v1::DropCounters::descriptor();
  ASSERT_GE(d->field_count(), 10);
  for (int i = 0; i < d->field_count(); ++i) {
    const auto *f = d->field(i);
    // metrics_text finds the causes by reflection, the uint64 fields only.
    ASSERT_EQ(f->cpp_type(), google::protobuf::FieldDescriptor::CPPTYPE_UINT64) << f->name() << " is not a uint64";
    const auto v = m.value("polard_frames_dropped_total", {{"cause", f->name()}});
    ASSERT_TRUE(v) << f->name();
    EXPECT_EQ(*v, std::to_string(status.drops().GetReflection()->GetUInt64(status.drops(), f))) << f->name();
  }
  EXPECT_EQ(m.find("polard_frames_dropped_total").size(), std::size_t(d->field_count()));
}

TEST(MetricsText, CameraStateIsOneGaugePerState) {
  const std::pair<v1::CameraState, const char *> states[] = {{v1::CAMERA_STATE_IDLE, "idle"},
                                                             {v1::CAMERA_STATE_OPENED, "opened"},
                                                             {v1::CAMERA_STATE_STREAMING, "streaming"},
                                                             {v1::CAMERA_STATE_LOST, "lost"},
                                                             {v1::CAMERA_STATE_REOPENING, "reopening"}};
  for (const auto &[state, name] : states) {
    auto s = full_status();
    s.set_state(state);
    const auto m = parse_metrics(metrics_text(s));
    ASSERT_EQ(m.find("polard_camera_state").size(), 5u);
    for (const auto &[other, other_name] : states)
      EXPECT_EQ(m.value("polard_camera_state", {{"state", other_name}}), other == state ? "1" : "0")
          << "state " << name << ", sample " << other_name;
  }
}

TEST(MetricsText, TemperatureOnlyWhenTheCameraHasOne) {
  auto s = full_status();
  EXPECT_EQ(parse_metrics(metrics_text(s)).value("polard_camera_temperature_celsius"), "41.25");
  s.clear_camera_temperature_c();
  const auto m = parse_metrics(metrics_text(s));
  EXPECT_TRUE(m.find("polard_camera_temperature_celsius").empty());
  EXPECT_EQ(m.family("polard_camera_temperature_celsius"), nullptr);
}

TEST(MetricsText, TheCameraClockOnlyOnceItsMappingHolds) {
  auto s = full_status();
  auto m = parse_metrics(metrics_text(s));
  EXPECT_EQ(m.value("polard_camera_clock_drift_ppm"), "-37.5");
  EXPECT_EQ(m.value("polard_camera_clock_uncertainty_seconds"), "1.25e-05");
  EXPECT_EQ(m.value("polard_camera_clock_resets_total"), "2");
  s.clear_device_clock();
  m = parse_metrics(metrics_text(s));
  for (const char *name : {"polard_camera_clock_drift_ppm", "polard_camera_clock_uncertainty_seconds",
                           "polard_camera_clock_resets_total"})
    EXPECT_EQ(m.family(name), nullptr) << name;
}

TEST(MetricsText, TriggersByResultAndTheWait) {
  auto s = full_status();
  const auto m = parse_metrics(metrics_text(s));
  EXPECT_EQ(m.value("polard_camera_waiting_for_trigger"), "1");
  const auto *f = m.family("polard_triggers_total");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(m.value("polard_triggers_total", {{"result", "sent"}}), "12");
  EXPECT_EQ(m.value("polard_triggers_total", {{"result", "answered"}}), "11");
  EXPECT_EQ(m.value("polard_triggers_total", {{"result", "missed"}}), "1");
}

TEST(MetricsText, LatencyHistogramInSeconds) {
  const auto status = full_status();
  const auto m = parse_metrics(metrics_text(status));
  const auto *f = m.family("polard_frame_latency_seconds");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->type, "histogram");
  const auto buckets = m.find("polard_frame_latency_seconds_bucket");
  ASSERT_EQ(buckets.size(), 13u); // 12 bounds and +Inf
  const char *le[] = {"0.001", "0.002", "0.005", "0.01", "0.02", "0.05", "0.1", "0.2", "0.5", "1", "2", "5", "+Inf"};
  for (std::size_t i = 0; i < 13; ++i) {
    EXPECT_EQ(buckets[i].labels.at("le"), le[i]);
    const auto want = i < 12 ? status.latency().bucket_counts(int(i)) : status.latency().count();
    EXPECT_EQ(buckets[i].value, std::to_string(want)) << le[i];
  }
  EXPECT_EQ(m.value("polard_frame_latency_seconds_count"), std::to_string(status.latency().count()));
  EXPECT_EQ(m.value("polard_frame_latency_seconds_sum"), "30"); // 30e6 ns * 1000 = 30 s
  EXPECT_EQ(m.value("polard_processing_seconds_bucket", {{"le", "0.02"}}),
            std::to_string(status.processing().bucket_counts(4)));
  EXPECT_EQ(m.value("polard_processing_seconds_count"), std::to_string(status.processing().count()));
}

TEST(MetricsText, AnEmptyHistogramHasItsInfBucket) {
  v1::StatusReply s; // a daemon before its first frame, as far as these fields go
  s.mutable_camera()->set_serial("S");
  const auto m = parse_metrics(metrics_text(s));
  for (const auto &e : m.errors)
    ADD_FAILURE() << e;
  EXPECT_EQ(m.value("polard_frame_latency_seconds_bucket", {{"le", "+Inf"}}), "0");
  EXPECT_EQ(m.value("polard_frame_latency_seconds_count"), "0");
  EXPECT_EQ(m.value("polard_frame_latency_seconds_sum"), "0");
}

TEST(MetricsText, LabelValuesAreEscaped) {
  const auto text = metrics_text(full_status());
  EXPECT_NE(text.find(R"(model="IMX250MZR \"fake\" \\ cam\nline2")"), std::string::npos) << text;
  const auto m = parse_metrics(text);
  const auto info = m.find("polard_camera_info");
  ASSERT_EQ(info.size(), 1u);
  EXPECT_EQ(info[0].labels.at("model"), "IMX250MZR \"fake\" \\ cam\nline2");
}

TEST(MetricsText, BuildInfoNamesTheDemosaicer) {
  const auto m = parse_metrics(metrics_text(full_status()));
  const auto info = m.find("polard_build_info");
  ASSERT_EQ(info.size(), 1u);
  EXPECT_EQ(info[0].value, "1");
  EXPECT_EQ(info[0].labels.at("version"), "0.9.1");
  EXPECT_EQ(info[0].labels.at("method"), "pfadn");
  EXPECT_EQ(info[0].labels.at("kernel_tier"), "avx2");
  EXPECT_EQ(info[0].labels.at("precision"), "fp32");
  EXPECT_EQ(info[0].labels.at("model"), "pfadn-default");
  EXPECT_EQ(info[0].labels.at("overload"), "latest");
  EXPECT_EQ(m.value("polard_uptime_seconds"), "123.5");
  EXPECT_EQ(m.value("polard_fps_in"), "24.5");
  EXPECT_EQ(m.value("polard_fps_out"), "23.75");
  EXPECT_EQ(m.value("polard_queue_depth"), "2");
  EXPECT_EQ(m.value("polard_queue_capacity"), "8");
  EXPECT_EQ(m.value("polard_subscribers"), "2");
}

TEST(MetricsText, RecordingAndHttpOnlyWhenTheStatusHasThem) {
  auto s = full_status();
  s.clear_recording();
  s.clear_http();
  const auto m = parse_metrics(metrics_text(s));
  for (const auto &f : m.families) {
    EXPECT_NE(f.name.rfind("polard_recording_", 0), 0u) << f.name;
    EXPECT_NE(f.name.rfind("polard_http_", 0), 0u) << f.name;
  }
  EXPECT_TRUE(m.value("polard_frames_received_total"));
}

// Prometheus' own Python parser (python3-prometheus-client) reads every family with its
// type: none falls back to "untyped" (a sample outside its TYPE line would).
TEST(MetricsText, PrometheusClientParsesIt) {
  if (std::system("/usr/bin/python3 -c 'import prometheus_client.parser' 2>/dev/null") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with prometheus_client (python3-prometheus-client) is not installed";
  const std::string text = metrics_text(full_status());
  char path[] = "/tmp/polar-metrics-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  std::ofstream(path, std::ios::binary) << text;
  const std::string check =
      "import sys\n"
      "from prometheus_client.parser import text_string_to_metric_families as parse\n"
      "fams = list(parse(open(sys.argv[1]).read()))\n"
      "bad = [f.name for f in fams if f.type == 'untyped']\n"
      "names = [f.name for f in fams]\n"
      "assert not bad, 'untyped: %s' % bad\n"
      "assert len(names) == len(set(names)), 'twice: %s' % names\n"
      "print(len(fams))\n";
  const std::string script = std::string(path) + ".py";
  std::ofstream(script) << check;
  const std::string out_file = std::string(path) + ".out";
  const int rc = std::system(("/usr/bin/python3 " + script + " " + path + " >" + out_file + " 2>&1").c_str());
  std::ifstream out_in(out_file);
  const std::string out((std::istreambuf_iterator<char>(out_in)), std::istreambuf_iterator<char>());
  std::remove(path);
  std::remove(script.c_str());
  std::remove(out_file.c_str());
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(std::stoul(out), parse_metrics(text).families.size()) << out;
}

} // namespace
} // namespace polar::web
