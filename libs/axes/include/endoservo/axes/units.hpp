#pragma once
// Conversion between the axes' physical units and the drives' increments (microsteps):
// push-pull in mm through the ball screw's lead, rotation in deg through the pulley ratio.
// Pure functions, unit-tested without a bus.
#include <cstdint>

namespace endoservo::axes {

/// Increments per mm of a ball screw: one motor revolution (steps x microsteps increments)
/// advances the nut by one lead. Throws AxesError for a non-positive value.
double countsPerMm(double lead_mm_per_rev, int motor_steps_per_rev, int microsteps);
/// Increments per degree of the output pulley: `pulley_ratio` motor revolutions turn the
/// output once (360 deg). Throws AxesError for a non-positive value.
double countsPerDeg(double pulley_ratio, int motor_steps_per_rev, int microsteps);

/// One axis' scale: physical unit (mm or deg) <-> drive increments, with the direction.
struct AxisScale {
  double counts_per_unit = 1.0;  ///< increments per mm (push-pull) or per deg (rotation)
  bool inverted = false;         ///< positive physical motion is negative drive motion

  /// Rounded to the nearest increment; throws AxesError when it does not fit INTEGER32 (or
  /// is not finite), so a wrong scale can never wrap into a fast opposite motion.
  int32_t toCounts(double units) const;
  double toUnits(int32_t counts) const;
  /// For unsigned drive parameters (0x6083 accelerations): |units| in increments, rounded,
  /// saturated to UNSIGNED32; throws AxesError when not finite.
  uint32_t toUnsignedCounts(double units) const;
};

}  // namespace endoservo::axes
