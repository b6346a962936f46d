#pragma once
// Points and values in error messages: one decimal, fixed.
#include <sstream>
#include <string>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

inline std::string num(double v) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << v;
  return os.str();
}

inline std::string fmt(const PointPx& p) { return "(" + num(p.x()) + ", " + num(p.y()) + ")"; }

}  // namespace endoservo::roadmap::internal
