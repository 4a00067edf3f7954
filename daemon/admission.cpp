#include "admission.hpp"

#include <algorithm>
#include <stdexcept>

namespace dnfkit::daemon {

Admission::Admission(double deadline_seconds, std::size_t capacity)
    : deadline_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(deadline_seconds))),
      capacity_(capacity) {
  if (!(deadline_seconds > 0) || capacity == 0) throw std::invalid_argument("admission: deadline and capacity must be positive");
}

void Admission::evict_oldest() {
  if (waiting_.empty()) return;
  // The oldest has had the longest to send its token. Its close() leaves
  // (and so shortens the list) or not; either way it goes.
  auto oldest = std::move(waiting_.front());
  waiting_.pop_front();
  ++evicted_;
  if (oldest.close) oldest.close();
}

Admission::Ticket Admission::enter(std::function<void()> close) {
  while (waiting_.size() >= capacity_) evict_oldest();
  const Ticket ticket = next_++;
  waiting_.push_back({ticket, std::move(close)});
  return ticket;
}

void Admission::leave(Ticket ticket) noexcept {
  const auto it = std::find_if(waiting_.begin(), waiting_.end(), [&](const Waiting& w) { return w.ticket == ticket; });
  if (it != waiting_.end()) waiting_.erase(it);
}

nlohmann::json Admission::counters() const {
  return {{"waiting", waiting_.size()}, {"admitted", admitted_}, {"timed_out", timed_out_},
          {"refused", refused_},        {"evicted", evicted_}};
}

}  // namespace dnfkit::daemon
