// ReplyBudget and charged messages: the accounting behind the control socket's
// back-pressure. Replies are admitted against the per-client and global limits (errors
// with their extra room), charges come back when ZeroMQ frees a message, and a client
// that holds nothing costs nothing.
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <zmq.hpp>

#include "control/charged_message.h"
#include "control/reply_budget.h"

namespace {

using namespace polar::control;

ReplyLimits small_limits() {
  ReplyLimits l;
  l.global_bytes = 1000;
  l.client_bytes = 400;
  l.client_error_bytes = 50;
  l.global_error_bytes = 100;
  return l;
}

TEST(ReplyBudgetTest, RepliesAreHeldToTheClientLimitAndErrorsGetTheirRoom) {
  ReplyBudget b(small_limits());
  EXPECT_EQ(b.admit("a", 300, false), Admission::Accept);
  b.charge("a", 300);
  EXPECT_EQ(b.admit("a", 100, false), Admission::Accept) << "exactly at the limit";
  EXPECT_EQ(b.admit("a", 101, false), Admission::OverClient);
  b.charge("a", 100);
  EXPECT_EQ(b.held("a"), 400u);
  // A BUSY error still fits in the room kept for errors, until that is full too.
  EXPECT_EQ(b.admit("a", 50, true), Admission::Accept);
  EXPECT_EQ(b.admit("a", 51, true), Admission::OverClient);
  // Another client is not held back by a's share.
  EXPECT_EQ(b.admit("b", 400, false), Admission::Accept);
}

TEST(ReplyBudgetTest, TheGlobalLimitBoundsAllClientsTogether) {
  ReplyBudget b(small_limits());
  b.charge("a", 400);
  b.charge("b", 400);
  EXPECT_EQ(b.admit("c", 200, false), Admission::Accept);
  EXPECT_EQ(b.admit("c", 201, false), Admission::OverGlobal);
  EXPECT_EQ(b.admit("c", 300, true), Admission::Accept) << "errors have the global error room";
  EXPECT_EQ(b.admit("c", 301, true), Admission::OverGlobal);
  EXPECT_EQ(b.held_total(), 800u);
  EXPECT_EQ(b.counters().clients_holding, 2u);
}

TEST(ReplyBudgetTest, OneReplyLargerThanTheLimitsIsServedWhenNothingIsHeld) {
  ReplyBudget b(small_limits());
  EXPECT_EQ(b.admit("a", 5000, false), Admission::Accept);
  b.charge("a", 5000);
  EXPECT_EQ(b.admit("b", 1, false), Admission::OverGlobal) << "but only one at a time";
  EXPECT_EQ(b.admit("a", 1, false), Admission::OverClient);
  b.release("a", 5000);
  EXPECT_EQ(b.admit("b", 5000, false), Admission::Accept);
}

TEST(ReplyBudgetTest, ReleasesReturnBytesAndForgetClientsThatHoldNothing) {
  ReplyBudget b(small_limits());
  b.charge("a", 300);
  b.charge("a", 100);
  b.charge("b", 50);
  b.release("a", 300);
  EXPECT_EQ(b.held("a"), 100u);
  b.release("a", 100);
  b.release("b", 50);
  const auto c = b.counters();
  EXPECT_EQ(c.held_bytes, 0u);
  EXPECT_EQ(c.clients_holding, 0u);
  EXPECT_EQ(c.peak_held_bytes, 450u);
  EXPECT_EQ(c.charged_messages, 3u);
  EXPECT_EQ(c.released_messages, 4u - 1u);
  // A release beyond what is held (cannot happen) does not wrap around.
  b.release("z", 10);
  EXPECT_EQ(b.held_total(), 0u);
}

TEST(ChargedMessageTest, TheChargeLastsExactlyAsLongAsTheMessage) {
  auto budget = std::make_shared<ReplyBudget>(small_limits());
  {
    zmq::message_t m = charged_message({budget, "a", 20 + kMessageOverheadBytes}, std::string("twenty bytes of text"));
    EXPECT_EQ(m.to_string(), "twenty bytes of text");
    EXPECT_EQ(budget->held("a"), 20 + kMessageOverheadBytes);
    zmq::message_t moved(std::move(m));
    EXPECT_EQ(budget->held("a"), 20 + kMessageOverheadBytes) << "a move is not a release";
  }
  EXPECT_EQ(budget->held_total(), 0u);

  // A shared plane: the owner lives until the message goes.
  auto plane = std::make_shared<std::string>(1000, 'x');
  std::weak_ptr<std::string> watch = plane;
  {
    zmq::message_t m = charged_message({budget, "b", 1000}, plane, plane->data(), plane->size());
    plane.reset();
    EXPECT_FALSE(watch.expired());
    EXPECT_EQ(budget->held("b"), 1000u);
  }
  EXPECT_TRUE(watch.expired());
  EXPECT_EQ(budget->held_total(), 0u);
}

TEST(ChargedMessageTest, AChargeOutlivingItsServerStillReleasesSafely) {
  std::weak_ptr<ReplyBudget> watch;
  zmq::message_t m;
  {
    auto budget = std::make_shared<ReplyBudget>(small_limits());
    watch = budget;
    m = charged_message({budget, "a", 10}, std::string("0123456789"));
  }
  EXPECT_FALSE(watch.expired()) << "the message keeps the budget";
  m = zmq::message_t();
  EXPECT_TRUE(watch.expired());
}

} // namespace
