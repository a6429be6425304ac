// contrib/'s Grafana dashboard and Prometheus rules use only metrics polard writes: every
// polard_... name in them is a sample of metrics_text() (of a status with every part set).
#include <fstream>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <regex>
#include <set>
#include <sstream>

#include "metrics_parse.h"
#include "metrics_status_example.h"
#include "web/metrics_text.h"

namespace polar::web {
namespace {

std::string read_source(const std::string &relative) {
  std::ifstream in(std::string(POLAR_SOURCE_DIR) + "/" + relative, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::set<std::string> metric_names_in(const std::string &text) {
  static const std::regex name_re("polard_[a-z0-9_]*[a-z0-9]");
  std::set<std::string> names;
  for (std::sregex_iterator it(text.begin(), text.end(), name_re), end; it != end; ++it)
    names.insert(it->str());
  return names;
}

std::set<std::string> sample_names() {
  std::set<std::string> names;
  for (const auto &s : test::parse_metrics(metrics_text(test::full_status())).samples)
    names.insert(s.name);
  return names;
}

TEST(MetricsDashboard, GrafanaDashboardParsesAndUsesOnlyPolardsMetrics) {
  const auto text = read_source("contrib/grafana/polard-dashboard.json");
  ASSERT_FALSE(text.empty()) << "contrib/grafana/polard-dashboard.json missing";
  google::protobuf::Struct dashboard;
  const auto parsed = google::protobuf::util::JsonStringToMessage(text, &dashboard);
  ASSERT_TRUE(parsed.ok()) << parsed.ToString();
  ASSERT_TRUE(dashboard.fields().count("panels"));
  EXPECT_GE(dashboard.fields().at("panels").list_value().values_size(), 8);
  const auto known = sample_names();
  const auto used = metric_names_in(text);
  EXPECT_GE(used.size(), 10u);
  for (const auto &name : used) {
    EXPECT_TRUE(known.count(name)) << "the dashboard uses " << name << ", which /metrics does not have";
  }
  // The template variable the issue asks for.
  EXPECT_NE(text.find("label_values(polard_build_info, camera_serial)"), std::string::npos);
}

TEST(MetricsDashboard, PrometheusRulesUseOnlyPolardsMetrics) {
  const auto known = sample_names();
  for (const char *file : {"contrib/prometheus/polard.yml", "contrib/prometheus/polard-alerts.yml"}) {
    const auto text = read_source(file);
    ASSERT_FALSE(text.empty()) << file << " missing";
    for (const auto &name : metric_names_in(text)) {
      EXPECT_TRUE(known.count(name)) << file << " uses " << name << ", which /metrics does not have";
    }
  }
}

} // namespace
} // namespace polar::web
