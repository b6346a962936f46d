#include "endoservo/core/length_config.hpp"

#include <sstream>

namespace endoservo::core {

double PxOrMm::px(double mm_per_px) const {
  if (!in_mm) return value;
  if (!(mm_per_px > 0.0)) {
    throw ConfigError(file, key, line,
                      "a length in mm needs the image's pixel spacing, and none is known yet (no roadmap "
                      "with pixel_spacing_mm, no calibration); give it in px instead");
  }
  return value / mm_per_px;
}

std::string PxOrMm::text() const {
  std::ostringstream s;
  s << value << (in_mm ? " mm" : " px");
  return s.str();
}

PxOrMm readPxOrMm(const ConfigNode& section, const std::string& stem, double lo_px, double hi_px,
                  double lo_mm, double hi_mm) {
  const std::string px_key = stem + "_px", mm_key = stem + "_mm";
  const bool has_px = section.has(px_key), has_mm = section.has(mm_key);
  if (has_px && has_mm) section.fail(mm_key, "give " + px_key + " or " + mm_key + ", not both");
  if (!has_px && !has_mm) section.fail(px_key, "required key is missing (or give " + mm_key + ")");
  PxOrMm length;
  length.in_mm = has_mm;
  const std::string& key = has_mm ? mm_key : px_key;
  length.value = has_mm ? section.getInRange(mm_key, lo_mm, hi_mm) : section.getInRange(px_key, lo_px, hi_px);
  length.key = section.path().empty() ? key : section.path() + "." + key;
  length.file = section.file();
  length.line = section.yaml()[key].Mark().line + 1;
  return length;
}

}  // namespace endoservo::core
