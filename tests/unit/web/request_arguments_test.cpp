// web/request_arguments.h: the query string and the live view's arguments, each refusal
// naming the key and the value (the server answers them 400; WebServerTest and
// LiveViewTest see them over HTTP, fuzz/web_query_fuzz.cpp with hostile URLs).
#include "web/request_arguments.h"

#include <gtest/gtest.h>

namespace polar::web {
namespace {

TEST(DecodeQuery, NoneOrEmptyIsNoKeys) {
  EXPECT_TRUE(decode_query(nullptr)->empty());
  EXPECT_TRUE(decode_query("")->empty());
}

TEST(DecodeQuery, DecodesPercentAndPlusAsForms) {
  auto q = decode_query("view=aolp&token=a%2Bb+c&x=");
  ASSERT_TRUE(q.ok()) << q.message();
  EXPECT_EQ(q->size(), 3u);
  EXPECT_EQ(q->at("view"), "aolp");
  EXPECT_EQ(q->at("token"), "a+b c");
  EXPECT_EQ(q->at("x"), "");
}

TEST(DecodeQuery, AKeyGivenTwiceIsRefusedByName) {
  auto q = decode_query("x=1&y=2&x=3");
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.message(), "bad query: 'x' is given twice; each query key at most once");
}

TEST(DecodeQuery, ABadEscapeOrAKeyWithoutValueIsRefused) {
  for (const char *bad : {"x=%zz", "x", "x=1&y", "%00=1"}) {
    auto q = decode_query(bad);
    EXPECT_FALSE(q.ok()) << bad;
    EXPECT_EQ(q.message().rfind("bad query: ", 0), 0u) << bad << ": " << q.message();
  }
}

TEST(PixelArguments, TakesWholeNumbersFromZero) {
  auto p = pixel_arguments({{"x", "0"}, {"y", "2047"}});
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ(p->x, 0);
  EXPECT_EQ(p->y, 2047);
}

TEST(PixelArguments, EachRefusalNamesTheKeyAndTheValue) {
  struct Case {
    Query query;
    std::string message;
  };
  const Case cases[] = {
      {{{"y", "1"}}, "/api/pixel needs x: /api/pixel?x=COLUMN&y=ROW (full-resolution pixels)"},
      {{{"x", "1"}}, "/api/pixel needs y: /api/pixel?x=COLUMN&y=ROW (full-resolution pixels)"},
      {{{"x", "-1"}, {"y", "1"}}, "x = '-1' is not a pixel: a whole number from 0"},
      // Found by web_query_fuzz: from_chars reads "-000" as 0.
      {{{"x", "-000"}, {"y", "1"}}, "x = '-000' is not a pixel: a whole number from 0"},
      {{{"x", "+1"}, {"y", "1"}}, "x = '+1' is not a pixel: a whole number from 0"},
      {{{"x", "1"}, {"y", "1.5"}}, "y = '1.5' is not a pixel: a whole number from 0"},
      {{{"x", " 1"}, {"y", "1"}}, "x = ' 1' is not a pixel: a whole number from 0"},
      {{{"x", ""}, {"y", "1"}}, "x = '' is not a pixel: a whole number from 0"},
      {{{"x", "99999999999999999999999"}, {"y", "1"}},
       "x = '99999999999999999999999' is not a pixel: a whole number from 0"},
      {{{"x", "1"}, {"y", "1"}, {"z", "1"}}, "/api/pixel takes x and y only, not 'z'"},
  };
  for (const auto &c : cases) {
    auto p = pixel_arguments(c.query);
    ASSERT_FALSE(p.ok()) << c.message;
    EXPECT_EQ(p.message(), c.message);
  }
}

TEST(StreamArguments, CompositeUnlessAViewIsNamed) {
  EXPECT_EQ(*stream_arguments({}), views::View::Composite);
  EXPECT_EQ(*stream_arguments({{"view", "dolp"}}), views::View::Dolp);
}

TEST(StreamArguments, AnUnknownViewOrKeyIsRefusedByName) {
  EXPECT_EQ(stream_arguments({{"view", "hsv"}}).message(),
            "view = 'hsv' is not a view: composite, intensity, aolp or dolp");
  EXPECT_EQ(stream_arguments({{"fps", "5"}}).message(), "/stream.mjpg takes view only, not 'fps'");
}

} // namespace
} // namespace polar::web
