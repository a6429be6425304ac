#include "control/reply_budget.h"

#include <algorithm>

namespace polar::control {

Admission ReplyBudget::admit(const std::string &client, std::size_t bytes, bool error) const {
  std::lock_guard lock(mutex_);
  if (total_ == 0)
    return Admission::Accept;
  const auto it = clients_.find(client);
  const std::size_t mine = it == clients_.end() ? 0 : it->second;
  const std::size_t client_cap = limits_.client_bytes + (error ? limits_.client_error_bytes : 0);
  const std::size_t global_cap = limits_.global_bytes + (error ? limits_.global_error_bytes : 0);
  if (mine > 0 && mine + bytes > client_cap)
    return Admission::OverClient;
  if (total_ + bytes > global_cap)
    return Admission::OverGlobal;
  return Admission::Accept;
}

void ReplyBudget::charge(const std::string &client, std::size_t bytes) {
  std::lock_guard lock(mutex_);
  clients_[client] += bytes;
  total_ += bytes;
  peak_ = std::max(peak_, total_);
  ++charged_;
}

void ReplyBudget::release(const std::string &client, std::size_t bytes) {
  std::lock_guard lock(mutex_);
  ++released_;
  total_ -= std::min(total_, bytes);
  auto it = clients_.find(client);
  if (it == clients_.end())
    return;
  it->second -= std::min(it->second, bytes);
  if (it->second == 0)
    clients_.erase(it); // a client that left costs nothing afterwards
}

std::size_t ReplyBudget::held(const std::string &client) const {
  std::lock_guard lock(mutex_);
  const auto it = clients_.find(client);
  return it == clients_.end() ? 0 : it->second;
}

std::size_t ReplyBudget::held_total() const {
  std::lock_guard lock(mutex_);
  return total_;
}

ReplyBudgetCounters ReplyBudget::counters() const {
  std::lock_guard lock(mutex_);
  return {total_, peak_, clients_.size(), charged_, released_};
}

} // namespace polar::control
