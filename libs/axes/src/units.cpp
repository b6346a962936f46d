#include "endoservo/axes/units.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "endoservo/axes/slave_axes.hpp"

namespace endoservo::axes {

namespace {
void requirePositive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw AxesError(std::string("axes: ") + what + " must be positive, not " + std::to_string(v));
  }
}
}  // namespace

double countsPerMm(double lead_mm_per_rev, int motor_steps_per_rev, int microsteps) {
  requirePositive(lead_mm_per_rev, "lead_mm_per_rev");
  requirePositive(motor_steps_per_rev, "motor_steps_per_rev");
  requirePositive(microsteps, "microsteps");
  return double(motor_steps_per_rev) * microsteps / lead_mm_per_rev;
}

double countsPerDeg(double pulley_ratio, int motor_steps_per_rev, int microsteps) {
  requirePositive(pulley_ratio, "pulley_ratio");
  requirePositive(motor_steps_per_rev, "motor_steps_per_rev");
  requirePositive(microsteps, "microsteps");
  return double(motor_steps_per_rev) * microsteps * pulley_ratio / 360.0;
}

int32_t AxisScale::toCounts(double units) const {
  const double counts = std::round(units * counts_per_unit * (inverted ? -1.0 : 1.0));
  if (!std::isfinite(counts) || counts > std::numeric_limits<int32_t>::max() ||
      counts < std::numeric_limits<int32_t>::min()) {
    throw AxesError("axes: " + std::to_string(units) + " (x " + std::to_string(counts_per_unit) +
                    " increments/unit) does not fit the drive's INTEGER32");
  }
  return static_cast<int32_t>(counts);
}

double AxisScale::toUnits(int32_t counts) const {
  return double(counts) / counts_per_unit * (inverted ? -1.0 : 1.0);
}

uint32_t AxisScale::toUnsignedCounts(double units) const {
  const double counts = std::round(std::fabs(units) * counts_per_unit);
  if (!std::isfinite(counts)) {
    throw AxesError("axes: " + std::to_string(units) + " is not a finite drive parameter");
  }
  if (counts > std::numeric_limits<uint32_t>::max()) return std::numeric_limits<uint32_t>::max();
  return static_cast<uint32_t>(counts);
}

}  // namespace endoservo::axes
