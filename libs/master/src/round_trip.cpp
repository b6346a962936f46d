#include "endoservo/master/round_trip.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace endoservo::master {

void RoundTripMeter::onSent(int64_t sequence, int64_t utime) {
  if (sequence < 0) return;
  sent_[static_cast<size_t>(sequence) % kRemembered] = {sequence, utime, false};
}

std::optional<int64_t> RoundTripMeter::onStatus(int64_t sequence, int64_t command_utime, int64_t held_us,
                                                int64_t arrival_utime) {
  if (sequence < 0) return std::nullopt;
  Sent& s = sent_[static_cast<size_t>(sequence) % kRemembered];
  if (s.sequence != sequence || s.utime != command_utime || s.measured) return std::nullopt;
  s.measured = true;
  const int64_t rtt = arrival_utime - command_utime - held_us;
  if (samples_us_.size() < kMaxSamples) samples_us_.push_back(rtt);
  return rtt;
}

int64_t RoundTripMeter::quantileUs(double q) const {
  if (samples_us_.empty()) return 0;
  std::vector<int64_t> sorted = samples_us_;
  std::sort(sorted.begin(), sorted.end());
  const auto at = static_cast<size_t>(std::lround(std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1)));
  return sorted[at];
}

std::string RoundTripMeter::summary() const {
  if (samples_us_.empty()) return "round trip: none measured";
  char text[128];
  std::snprintf(text, sizeof text, "round trip n=%zu p50 %.1f ms p99 %.1f ms max %.1f ms", samples_us_.size(),
                quantileUs(0.5) / 1000.0, quantileUs(0.99) / 1000.0, quantileUs(1.0) / 1000.0);
  return text;
}

}  // namespace endoservo::master
