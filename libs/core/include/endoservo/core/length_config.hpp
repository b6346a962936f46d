#pragma once
// A length a user gives either in pixels or in millimetres: config key `<stem>_px` or
// `<stem>_mm`, exactly one of them. A value in mm becomes px only once the image's spacing is
// known (the roadmap's pixel_spacing_mm), with px(); both keys, neither, or a mm value with no
// spacing known are ConfigErrors naming the key.
#include <string>

#include "endoservo/core/config.hpp"

namespace endoservo::core {

struct PxOrMm {
  double value = 0.0;  ///< in the unit of `key`
  bool in_mm = false;
  std::string key;     ///< the key path it came from, e.g. "servo_app.target_tolerance_mm"
  std::string file;    ///< the config file, for messages
  int line = 0;

  /// The length in px at `mm_per_px` (the image's spacing; 0 = unknown). Throws ConfigError
  /// naming the key when the value is in mm and the spacing is unknown.
  double px(double mm_per_px) const;
  /// "2 px" or "0.5 mm".
  std::string text() const;
};

/// Reads `<stem>_px` (in [lo_px, hi_px]) or `<stem>_mm` (in [lo_mm, hi_mm]) from `section`.
PxOrMm readPxOrMm(const ConfigNode& section, const std::string& stem, double lo_px, double hi_px,
                  double lo_mm, double hi_mm);

}  // namespace endoservo::core
