#pragma once
// The master link's round trip as the master console measures it, on its own clock alone: the
// terminal's servo status echoes the latest master command it took (servo_status_t
// master_sequence, master_utime, master_held_us), so that
//
//   round trip = the status's arrival here - the command's stamp (ours) - the terminal's hold
//
// needs no clock shared with the terminal (where chrony or PTP cannot be trusted). Pure: the
// caller hands in the times.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace endoservo::master {

class RoundTripMeter {
 public:
  /// A command this console sent (its sequence and stamp): only echoes of these are measured,
  /// so a status echoing another console's command measures nothing.
  void onSent(int64_t sequence, int64_t utime);
  /// A servo status arrived at `arrival_utime` (this host's wall clock), echoing command
  /// `sequence` stamped `command_utime`, which the terminal held `held_us` before the status.
  /// Returns the round trip in microseconds for the first echo of a command sent here;
  /// nullopt otherwise (no command echoed, not ours, or measured already).
  std::optional<int64_t> onStatus(int64_t sequence, int64_t command_utime, int64_t held_us,
                                  int64_t arrival_utime);

  size_t count() const { return samples_us_.size(); }
  /// The q-quantile (0..1) of the round trips measured, microseconds; 0 without any.
  int64_t quantileUs(double q) const;
  /// "round trip n=120 p50 1.2 ms p99 3.4 ms max 5.0 ms", or "round trip: none measured".
  std::string summary() const;

 private:
  static constexpr size_t kRemembered = 1024;  ///< sent commands kept: seconds at 200 Hz
  static constexpr size_t kMaxSamples = 100000;
  struct Sent {
    int64_t sequence = -1;
    int64_t utime = 0;
    bool measured = false;
  };
  std::vector<Sent> sent_ = std::vector<Sent>(kRemembered);  ///< by sequence modulo kRemembered
  std::vector<int64_t> samples_us_;
};

}  // namespace endoservo::master
