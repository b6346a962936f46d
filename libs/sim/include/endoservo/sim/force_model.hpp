#pragma once
// The load cell's proximal force: friction along the inserted wire, growing with its length
// and with the total turning of its path (capstan-like), signed by the direction of motion, plus
// a sharp, hardening rise when the tip is stopped (branch end, aneurysm dome, carina) and the
// pushed length buckles behind it, plus sensor noise.
#include <cstdint>
#include <random>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/wire.hpp"

namespace endoservo::sim {

struct ForceParams {
  /// Friction of the wire in the introducer sheath, N.
  double friction_base_n = 0.02;
  /// Friction per mm of wire inside the vessel, N/mm.
  double friction_per_mm_n = 0.0015;
  /// Relative friction increase per rad of total path turning (capstan effect), 1/rad.
  double friction_per_turning_rad = 0.35;
  /// Insertion speed at which friction reaches 76 % (tanh(1)) of its sliding value, mm/s: below
  /// it the wire is sticking rather than sliding.
  double sliding_velocity_mm_s = 0.3;
  /// Initial stiffness of a buckling wire behind a stopped tip, N/mm of slack.
  double contact_stiffness_n_mm = 0.25;
  /// Slack at which the contact force has doubled over the linear law, mm (the rise hardens as
  /// the wire presses against the wall).
  double contact_hardening_mm = 2.0;
  /// Sensor noise, standard deviation, N.
  double noise_sd_n = 0.005;
  /// Measuring range of the load cell, N: beyond it the reading is clipped and flagged.
  double range_n = 5.0;

  static ForceParams fromConfig(const core::ConfigNode& force);
};

struct ForceSample {
  double friction_n = 0.0;  ///< signed friction part, + while pushing
  double contact_n = 0.0;   ///< buckling/contact part (>= 0)
  double true_n = 0.0;      ///< friction + contact, before noise
  double measured_n = 0.0;  ///< what the load cell reads (noise, clipped to the range)
  bool overrange = false;   ///< |true + noise| exceeded the range
};

class ForceModel {
 public:
  ForceModel(ForceParams params, uint64_t seed);
  /// The force for a wire state and its current insertion velocity (mm/s, + = advancing).
  ForceSample sample(const WireState& wire, double insertion_velocity_mm_s);
  /// The noiseless part only (pure function of the inputs).
  ForceSample model(const WireState& wire, double insertion_velocity_mm_s) const;
  const ForceParams& params() const { return params_; }

 private:
  ForceParams params_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace endoservo::sim
