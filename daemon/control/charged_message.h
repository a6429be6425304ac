#pragma once
// A reply part whose bytes stay charged to a ReplyBudget for exactly as long as ZeroMQ
// holds them: the message is zero-copy, and its free callback (run by ZeroMQ's I/O thread
// once the part is written out, or wherever the last copy is closed: a client that left,
// a failed send, the socket closing) releases the charge and the data together.
#include <cstddef>
#include <memory>
#include <string>

#include <zmq.hpp>

#include "control/reply_budget.h"

namespace polar::control {

struct ReplyCharge {
  std::shared_ptr<ReplyBudget> budget;
  std::string client;
  std::size_t bytes = 0; // as charged: the data plus kMessageOverheadBytes
};

// `data` is moved into the message (a serialized Reply).
zmq::message_t charged_message(ReplyCharge charge, std::string data);
// `data`/`size` stay valid while `owner` lives (a snapshot plane, shared with the frame).
zmq::message_t charged_message(ReplyCharge charge, std::shared_ptr<const void> owner, const void *data,
                               std::size_t size);

} // namespace polar::control
