// The camera session state machine: every (from, to) pair is tried; exactly the legal
// ones change the state and reach the observer, the others are refused, logged and change
// nothing.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "camera/camera_state.h"

namespace polar::camera {
namespace {

using S = CameraState;

constexpr S kAll[] = {S::Idle, S::Opened, S::Streaming, S::Lost, S::Reopening};

// The design, written out independently of is_allowed_transition().
const std::set<std::pair<S, S>> &legal() {
  static const std::set<std::pair<S, S>> pairs = {
      {S::Idle, S::Opened},      {S::Idle, S::Lost}, // first open succeeded / failed
      {S::Opened, S::Streaming}, {S::Opened, S::Lost},    {S::Opened, S::Idle},    {S::Streaming, S::Lost},
      {S::Streaming, S::Opened}, {S::Streaming, S::Idle}, {S::Lost, S::Reopening}, {S::Lost, S::Idle}, //
      {S::Reopening, S::Opened}, {S::Reopening, S::Lost}, {S::Reopening, S::Idle},
  };
  return pairs;
}

// A legal path from Idle to `target`.
void drive_to(CameraSession &session, S target) {
  const std::vector<S> path = [&]() -> std::vector<S> {
    switch (target) {
    case S::Idle:
      return {};
    case S::Opened:
      return {S::Opened};
    case S::Streaming:
      return {S::Opened, S::Streaming};
    case S::Lost:
      return {S::Lost};
    case S::Reopening:
      return {S::Lost, S::Reopening};
    }
    return {};
  }();
  for (S s : path)
    ASSERT_TRUE(session.transition(s, "setup").ok());
  ASSERT_EQ(session.state(), target);
}

TEST(CameraState, TableMatchesDesign) {
  for (S from : kAll)
    for (S to : kAll)
      EXPECT_EQ(is_allowed_transition(from, to), legal().count({from, to}) == 1)
          << camera_state_name(from) << " -> " << camera_state_name(to);
}

TEST(CameraState, EveryPairIsAcceptedOrRefused) {
  int refused = 0;
  for (S from : kAll) {
    for (S to : kAll) {
      std::vector<std::string> observed, logged;
      CameraSession session(
          [&](S f, S t, std::string_view) {
            observed.push_back(std::string(camera_state_name(f)) + ">" + std::string(camera_state_name(t)));
          },
          [&](LogLevel, const std::string &line) { logged.push_back(line); });
      drive_to(session, from);
      observed.clear();
      const std::uint64_t entered_before = session.entered(to);
      const Status st = session.transition(to, "under test");
      const std::string name = std::string(camera_state_name(from)) + " -> " + std::string(camera_state_name(to));
      if (legal().count({from, to})) {
        EXPECT_TRUE(st.ok()) << name << ": " << st.message();
        EXPECT_EQ(session.state(), to) << name;
        EXPECT_EQ(session.entered(to), entered_before + 1) << name;
        ASSERT_EQ(observed.size(), 1u) << name;
        EXPECT_TRUE(logged.empty()) << name;
      } else {
        ++refused;
        EXPECT_FALSE(st.ok()) << name << " was accepted";
        EXPECT_EQ(session.state(), from) << name << " changed the state";
        EXPECT_EQ(session.entered(to), entered_before) << name;
        EXPECT_TRUE(observed.empty()) << name << " reached the observer";
        ASSERT_EQ(logged.size(), 1u) << name << " was not logged";
        EXPECT_NE(st.message().find(std::string(camera_state_name(from)) + " -> " + std::string(camera_state_name(to))),
                  std::string::npos)
            << st.message();
        EXPECT_NE(st.message().find("under test"), std::string::npos) << st.message();
      }
    }
  }
  EXPECT_EQ(refused, 25 - int(legal().size()));
}

TEST(CameraState, StartsIdleAndCountsEntries) {
  CameraSession session({}, [](LogLevel, const std::string &) {});
  EXPECT_EQ(session.state(), S::Idle);
  EXPECT_EQ(session.entered(S::Idle), 1u);
  const auto t0 = session.since();
  // Two outages: Streaming -> Lost -> Reopening -> Lost -> Reopening -> Opened -> Streaming.
  for (S s : {S::Opened, S::Streaming, S::Lost, S::Reopening, S::Lost, S::Reopening, S::Opened, S::Streaming})
    ASSERT_TRUE(session.transition(s, "cycle").ok()) << camera_state_name(s);
  EXPECT_EQ(session.entered(S::Lost), 2u);
  EXPECT_EQ(session.entered(S::Reopening), 2u);
  EXPECT_EQ(session.entered(S::Opened), 2u);
  EXPECT_EQ(session.entered(S::Streaming), 2u);
  EXPECT_GE(session.since(), t0);
}

TEST(CameraState, NamesAreDistinct) {
  std::set<std::string_view> names;
  for (S s : kAll)
    names.insert(camera_state_name(s));
  EXPECT_EQ(names.size(), 5u);
}

} // namespace
} // namespace polar::camera
