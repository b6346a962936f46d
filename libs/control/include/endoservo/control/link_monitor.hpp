#pragma once
// The master link as the terminal sees it: each master command's one-way delay (its arrival
// minus the master's own stamp, master_command_t.utime) and the commands lost on the way (gaps
// in their sequence), counted over a window of loop time.
//
// The delay is the link's only where the two hosts' clocks agree: on the robot chrony or PTP
// keeps them in step (docs/hardware.md), in the tests every host shares one kernel clock. Where
// the clocks cannot be trusted, the servo status echoes the latest command (sequence, stamp,
// how long the terminal held it) and the master measures the round trip with its own clock
// alone (master::RoundTripMeter, libs/master).
//
// Pure: no clock of its own; the caller hands in the times.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace endoservo::control {

/// The latest master command's link figures.
struct LinkReport {
  bool has_command = false;
  int64_t sequence = -1;          ///< the latest command's sequence
  int64_t sender_utime = 0;       ///< its stamp, the master's sample time (master's clock)
  int64_t arrival_wall_utime = 0; ///< its arrival, wall time of the terminal's clock
  int64_t delay_us = 0;           ///< arrival_wall_utime - sender_utime, microseconds
  int lost_recent = 0;            ///< commands lost (sequence gaps) within the window
  int64_t lost_total = 0;         ///< commands lost since the start
  int64_t reordered_total = 0;    ///< commands that came after a newer one (dropped)
};

class LinkMonitor {
 public:
  /// `loss_window_us`: how long a loss counts in lost_recent (loop time), > 0.
  explicit LinkMonitor(int64_t loss_window_us);

  /// A master command arrived; `arrived` commands arrived since the previous call, this one
  /// included (the terminal hands the loop only the latest of those that come within one
  /// period: the others are not lost). Returns false for one older than the latest taken (a
  /// packet reordered on the link: its sequence and stamp both behind), which the loop drops;
  /// a restarted console (sequence behind, stamp ahead) is taken and starts the count anew.
  bool onCommand(int64_t sequence, int64_t sender_utime, int64_t arrival_wall_utime,
                 int64_t arrival_loop_utime, int64_t arrived);
  /// The figures at loop time `now_utime` (losses older than the window no longer count).
  LinkReport report(int64_t now_utime) const;
  int64_t lossWindowUs() const { return loss_window_us_; }

 private:
  struct Loss {
    int64_t loop_utime;
    int64_t count;
  };
  /// The i-th gap held, oldest first (i < held_).
  Loss& loss(size_t i) { return losses_[(oldest_ + i) % losses_.size()]; }
  const Loss& loss(size_t i) const { return losses_[(oldest_ + i) % losses_.size()]; }
  void addLoss(int64_t loop_utime, int64_t count);

  int64_t loss_window_us_;
  LinkReport latest_;
  /// Gaps seen within the window, a ring reserved at construction: the loop's thread calls
  /// onCommand and never allocates (pruned on each command).
  std::vector<Loss> losses_;
  size_t oldest_ = 0;  ///< index in losses_ of the oldest gap held
  size_t held_ = 0;    ///< gaps held
};

}  // namespace endoservo::control
