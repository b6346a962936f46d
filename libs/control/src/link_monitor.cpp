#include "endoservo/control/link_monitor.hpp"

#include <algorithm>
#include <stdexcept>

namespace endoservo::control {

LinkMonitor::LinkMonitor(int64_t loss_window_us) : loss_window_us_(loss_window_us) {
  if (loss_window_us <= 0) throw std::invalid_argument("link monitor: the loss window must be > 0 us");
}

bool LinkMonitor::onCommand(int64_t sequence, int64_t sender_utime, int64_t arrival_wall_utime,
                            int64_t arrival_loop_utime, int64_t arrived) {
  if (latest_.has_command && sequence < latest_.sequence && sender_utime < latest_.sender_utime) {
    ++latest_.reordered_total;
    // It was counted lost when the newer one came: it is only late.
    for (auto it = losses_.rbegin(); it != losses_.rend(); ++it) {
      if (it->count == 0) continue;
      --it->count;
      --latest_.lost_total;
      break;
    }
    return false;
  }
  // A gap after the latest, less the commands that came but were passed over, is loss; a
  // restart (sequence behind, stamp ahead) counts none.
  const int64_t passed_over = std::max<int64_t>(0, arrived - 1);
  if (latest_.has_command && sequence > latest_.sequence + 1 + passed_over) {
    const int64_t lost = sequence - latest_.sequence - 1 - passed_over;
    losses_.push_back({arrival_loop_utime, lost});
    latest_.lost_total += lost;
  }
  while (!losses_.empty() && losses_.front().loop_utime < arrival_loop_utime - loss_window_us_)
    losses_.pop_front();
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
  for (const Loss& l : losses_)
    if (l.loop_utime >= now_utime - loss_window_us_) recent += l.count;
  r.lost_recent = static_cast<int>(recent);
  return r;
}

}  // namespace endoservo::control
