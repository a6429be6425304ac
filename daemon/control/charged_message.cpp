#include "control/charged_message.h"

#include <utility>

namespace polar::control {
namespace {

struct Held {
  ReplyCharge charge;
  std::string text;                  // owned bytes, or
  std::shared_ptr<const void> owner; // shared bytes
  ~Held() {
    if (charge.budget)
      charge.budget->release(charge.client, charge.bytes);
  }
};

void free_held(void *, void *hint) { delete static_cast<Held *>(hint); }

zmq::message_t make(std::unique_ptr<Held> held, const void *data, std::size_t size) {
  held->charge.budget->charge(held->charge.client, held->charge.bytes);
  // libzmq calls free_held exactly once, also when size is 0.
  zmq::message_t message(const_cast<void *>(data), size, &free_held, held.get());
  held.release();
  return message;
}

} // namespace

zmq::message_t charged_message(ReplyCharge charge, std::string data) {
  auto held = std::make_unique<Held>();
  held->charge = std::move(charge);
  held->text = std::move(data);
  const void *bytes = held->text.data();
  const std::size_t size = held->text.size();
  return make(std::move(held), bytes, size);
}

zmq::message_t charged_message(ReplyCharge charge, std::shared_ptr<const void> owner, const void *data,
                               std::size_t size) {
  auto held = std::make_unique<Held>();
  held->charge = std::move(charge);
  held->owner = std::move(owner);
  return make(std::move(held), data, size);
}

} // namespace polar::control
