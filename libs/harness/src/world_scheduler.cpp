#include "endoservo/harness/world_scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace endoservo::harness {
namespace {

int64_t periodUs(double hz, const char* what) {
  if (!(hz > 0.0) || !std::isfinite(hz))
    throw std::invalid_argument(std::string("world scheduler: ") + what + " rate " + std::to_string(hz) +
                                " Hz is not positive");
  return std::max<int64_t>(1, static_cast<int64_t>(std::llround(1e6 / hz)));
}

/// A task due at `next`: runs it, and moves `next` on by a period, or past `now` after a stall.
template <typename F>
void runIfDue(int64_t now, int64_t period, int64_t& next, const F& task) {
  if (next > now) return;
  if (task) task(now);
  next += period;
  if (next <= now - period) next = now + period;  // late by more than a period: no burst
}

}  // namespace

WorldRates WorldRates::fromConfig(const core::ConfigNode& s) {
  WorldRates r;
  // 1 Hz is a slideshow for debugging; beyond 1 kHz frames exceed any fluoroscope, force
  // readings any load-cell amplifier we would use, and master commands any haptic device.
  r.frame_hz = s.getInRange("frame_rate_hz", 1.0, 1000.0);
  r.physics_hz = s.getInRange("physics_rate_hz", 10.0, 10000.0);
  r.force_hz = s.getInRange("force_rate_hz", 1.0, 10000.0);
  r.master_hz = s.getInRange("master_rate_hz", 1.0, 10000.0);
  return r;
}

WorldScheduler::WorldScheduler(const WorldRates& rates, Tasks tasks)
    : tasks_(std::move(tasks)),
      physics_us_(periodUs(rates.physics_hz, "physics")),
      frame_us_(periodUs(rates.frame_hz, "frame")),
      force_us_(periodUs(rates.force_hz, "force")),
      master_us_(periodUs(rates.master_hz, "master")) {}

void WorldScheduler::start(int64_t start_utime, bool frame_done) {
  next_physics_ = start_utime + physics_us_;
  next_master_ = start_utime;
  next_force_ = start_utime;
  next_frame_ = frame_done ? start_utime + frame_us_ : start_utime;
}

void WorldScheduler::runPhysics(int64_t now_utime) {
  int steps = 0;
  while (next_physics_ <= now_utime) {
    if (++steps > kMaxCatchUpSteps) {
      const int64_t behind = now_utime - next_physics_ + physics_us_;
      const double dt_s = std::min(1.0, behind * 1e-6);
      if (tasks_.physics) tasks_.physics(now_utime, dt_s);
      next_physics_ = now_utime + physics_us_;
      return;
    }
    if (tasks_.physics) tasks_.physics(next_physics_, physics_us_ * 1e-6);
    next_physics_ += physics_us_;
  }
}

void WorldScheduler::runEvents(int64_t now_utime) {
  if (tasks_.master) runIfDue(now_utime, master_us_, next_master_, tasks_.master);
  runIfDue(now_utime, force_us_, next_force_, tasks_.force);
  runIfDue(now_utime, frame_us_, next_frame_, tasks_.frame);
}

int64_t WorldScheduler::nextDueUtime() const {
  int64_t next = std::min({next_physics_, next_force_, next_frame_});
  if (tasks_.master) next = std::min(next, next_master_);
  return next;
}

}  // namespace endoservo::harness
