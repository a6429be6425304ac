// The live page compiled into polard (web/live_assets.h): every file is in the resource,
// the page has the element ids the browser test reads, and "/" inlines script and style.
#include <gtest/gtest.h>

#include <string>

#include "web/live_assets.h"

namespace polar::web {
namespace {

std::string text(const LiveAsset &a) {
  gsize size = 0;
  const auto *data = static_cast<const char *>(g_bytes_get_data(a.bytes.get(), &size));
  return std::string(data, size);
}

TEST(ViewAssetsTest, EveryFileIsCompiledIn) {
  for (const auto &name : live_asset_names()) {
    LiveAsset a = live_asset(name);
    ASSERT_TRUE(a.bytes) << name;
    EXPECT_GT(g_bytes_get_size(a.bytes.get()), 100u) << name;
  }
  EXPECT_STREQ(live_asset("index.html").content_type, "text/html; charset=utf-8");
  EXPECT_STREQ(live_asset("live.js").content_type, "text/javascript; charset=utf-8");
  EXPECT_STREQ(live_asset("live.css").content_type, "text/css; charset=utf-8");
  EXPECT_FALSE(live_asset("live.gresource.xml").bytes);
  EXPECT_FALSE(live_asset("../index.html").bytes);
  EXPECT_FALSE(live_asset("").bytes);
}

TEST(ViewAssetsTest, ThePageHasTheElementsOthersRead) {
  const std::string page = text(live_asset("index.html"));
  for (const char *id : {"live-image", "status-state", "status-fps-in", "status-fps-out", "status-frames-published",
                         "status-drops", "pixel-readout", "view-select", "snapshot-button"})
    EXPECT_NE(page.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  for (const char *view : {"composite", "intensity", "aolp", "dolp"})
    EXPECT_NE(page.find(std::string("value=\"") + view + "\""), std::string::npos) << view;
}

TEST(ViewAssetsTest, TheServedPageInlinesScriptAndStyle) {
  const std::string page = live_page();
  EXPECT_EQ(page.find("src=\"assets/live.js\""), std::string::npos);
  EXPECT_EQ(page.find("href=\"assets/live.css\""), std::string::npos);
  EXPECT_NE(page.find(text(live_asset("live.js"))), std::string::npos);
  EXPECT_NE(page.find(text(live_asset("live.css"))), std::string::npos);
  EXPECT_NE(page.find("stream.mjpg"), std::string::npos);
}

} // namespace
} // namespace polar::web
