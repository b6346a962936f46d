#pragma once
// The one multi-rate scheduler of the simulated world: physics steps, master commands, force
// readings and frames, each at its own rate, in the caller's time (the steady clock or a
// SimulatedClock). endoservo-sim and the closed-loop run (endoservo-servo --sim, the
// end-to-end tests, the benchmarks) both run their world on it, so they cannot drift apart.
//
//   WorldScheduler sched(rates, {physics, master, force, frame});
//   sched.start(clock.monotonicUtime());
//   for (;;) { now = ...; sched.runPhysics(now); sched.runEvents(now); }
#include <cstdint>
#include <functional>

#include "endoservo/core/config.hpp"

namespace endoservo::harness {

/// Rates of the world's tasks (section `sim` of config/sim.yaml).
struct WorldRates {
  double physics_hz = 200.0;
  double frame_hz = 30.0;
  double force_hz = 100.0;
  double master_hz = 100.0;

  /// From `sim` (frame_rate_hz, physics_rate_hz, force_rate_hz, master_rate_hz), range-checked.
  static WorldRates fromConfig(const core::ConfigNode& sim_section);
};

class WorldScheduler {
 public:
  struct Tasks {
    /// One physics step of `dt_s` seconds ending at `end_utime` (the axis positions of that
    /// time move the wire).
    std::function<void(int64_t end_utime, double dt_s)> physics;
    std::function<void(int64_t now_utime)> master;  ///< empty: no master commands
    std::function<void(int64_t now_utime)> force;
    std::function<void(int64_t now_utime)> frame;
  };

  /// Throws std::invalid_argument for a rate that is not positive and finite.
  WorldScheduler(const WorldRates& rates, Tasks tasks);

  /// Time zero: the first physics step ends one physics period later; the first master
  /// command, force reading and frame are due at once (`frame_done`: the caller delivered the
  /// first frame itself, the next is one frame period later).
  void start(int64_t start_utime, bool frame_done = false);
  /// Every physics step due by `now_utime`, one physics period each, in order. After a stall
  /// of more than kMaxCatchUpSteps periods the rest goes in one longer step (at most 1 s).
  void runPhysics(int64_t now_utime);
  /// The master command, force reading and frame due by `now_utime`, in that order, each at
  /// most once per call. A task late by less than its period keeps its cadence; one late by
  /// more (a stall) resynchronises instead of catching up in a burst.
  void runEvents(int64_t now_utime);
  /// The earliest time a task is due.
  int64_t nextDueUtime() const;

  int64_t physicsPeriodUs() const { return physics_us_; }
  /// Most physics steps run one by one after a stall (20 x 5 ms = 100 ms at 200 Hz).
  static constexpr int kMaxCatchUpSteps = 20;

 private:
  Tasks tasks_;
  int64_t physics_us_, frame_us_, force_us_, master_us_;
  int64_t next_physics_ = 0, next_frame_ = 0, next_force_ = 0, next_master_ = 0;
};

}  // namespace endoservo::harness
