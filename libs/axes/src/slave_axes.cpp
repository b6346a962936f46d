#include "endoservo/axes/slave_axes.hpp"

namespace endoservo::axes {

const char* toString(AxisId a) {
  switch (a) {
    case AxisId::kPushPull: return "push_pull";
    case AxisId::kRotation: return "rotation";
  }
  return "unknown axis";
}

const char* toString(AxisStatus s) {
  switch (s) {
    case AxisStatus::kDisabled: return "disabled";
    case AxisStatus::kEnabled: return "enabled";
    case AxisStatus::kQuickStop: return "quick stop";
    case AxisStatus::kFault: return "fault";
    case AxisStatus::kLost: return "lost";
  }
  return "unknown";
}

}  // namespace endoservo::axes
