#include "endoservo/control/link_monitor.hpp"

#include <algorithm>
#include <stdexcept>

namespace endoservo::control {

namespace {
// Gaps held at most: one per command, so 10 s of commands at the console's 200 Hz, beyond any
// loss window in use (1 s). A gap beyond it is added to the newest held, which then counts a
// little longer than the window: more losses reported, never fewer.
constexpr size_t kMaxGapsHeld = 2000;
}  // namespace

LinkMonitor::LinkMonitor(int64_t loss_window_us) : loss_window_us_(loss_window_us), losses_(kMaxGapsHeld) {
  if (loss_window_us <= 0) throw std::invalid_argument("link monitor: the loss window must be > 0 us");
}

void LinkMonitor::addLoss(int64_t loop_utime, int64_t count) {
  if (held_ == losses_.size()) {
    Loss& newest = loss(held_ - 1);
    newest.loop_utime = loop_utime;
    newest.count += count;
    return;
  }
  ++held_;
  loss(held_ - 1) = {loop_utime, count};
}

bool LinkMonitor::onCommand(int64_t sequence, int64_t sender_utime, int64_t arrival_wall_utime,
                            int64_t arrival_loop_utime, int64_t arrived) {
  if (latest_.has_command && sequence < latest_.sequence && sender_utime < latest_.sender_utime) {
    ++latest_.reordered_total;
    // It was counted lost when the newer one came: it is only late.
    for (size_t i = held_; i-- > 0;) {
      if (loss(i).count == 0) continue;
      --loss(i).count;
      --latest_.lost_total;
      break;
    }
    return false;
  }
  // Gaps older than the window first: the ring then has room for this one.
  while (held_ > 0 && loss(0).loop_utime < arrival_loop_utime - loss_window_us_) {
    oldest_ = (oldest_ + 1) % losses_.size();
    --held_;
  }
  // A gap after the latest, less the commands that came but were passed over, is loss; a
  // restart (sequence behind, stamp ahead) counts none.
  const int64_t passed_over = std::max<int64_t>(0, arrived - 1);
  if (latest_.has_command && sequence > latest_.sequence + 1 + passed_over) {
    const int64_t lost = sequence - latest_.sequence - 1 - passed_over;
    addLoss(arrival_loop_utime, lost);
    latest_.lost_total += lost;
  }
  latest_.has_command = true;
  latest_.sequence = sequence;
  latest_.sender_utime = sender_utime;
  latest_.arrival_wall_utime = arrival_wall_utime;
  latest_.delay_us = arrival_wall_utime - sender_utime;
  return true;
}

LinkReport LinkMonitor::report(int64_t now_utime) const {
  LinkReport r = latest_;
  int64_t recent = 0;
  for (size_t i = 0; i < held_; ++i)
    if (loss(i).loop_utime >= now_utime - loss_window_us_) recent += loss(i).count;
  r.lost_recent = static_cast<int>(recent);
  return r;
}

}  // namespace endoservo::control
