#pragma once
// Boxes in text files (ground truth, tracker output, --init): "x,y,w,h" per line, comma or
// space separated, x,y the top-left corner. OTB files are 1-based (the top-left pixel is
// (1, 1)); the tracker's boxes are 0-based pixel-corner coordinates (see
// endoservo/tracking/types.hpp). The conversion happens here and nowhere else.
#include <string>
#include <vector>

#include "endoservo/tracking/types.hpp"

namespace endoservo::evaluation {

/// Where the pixel indices of a box file start.
enum class BoxOrigin {
  kOneBased,   ///< OTB / VOT ground truth: x = 1 is the left-most pixel column
  kZeroBased,  ///< x = 0 is the left-most pixel column (the tracker's own convention)
};

/// Parses one "x,y,w,h" (or "x y w h") line into a tracker box. Throws MalformedBox for
/// anything but four finite numbers, InvalidBox for a zero or negative width or height;
/// `file` and `line` (1-based) go into the message.
tracking::Box parseBoxLine(const std::string& text, BoxOrigin origin, const std::string& file,
                           int line);

/// Reads a whole box file, one box per line. Blank lines are accepted only at the end (a blank
/// line in the middle would shift every later box by one frame). Throws MissingInput when the
/// file cannot be opened, otherwise as parseBoxLine.
std::vector<tracking::Box> readBoxFile(const std::string& path, BoxOrigin origin);

/// One line "x,y,w,h" (2 decimals, comma separated) of a tracker box in `origin`'s convention.
std::string formatBoxLine(const tracking::Box& box, BoxOrigin origin);

/// Writes one line per box; throws WriteError when the file cannot be written.
void writeBoxFile(const std::string& path, const std::vector<tracking::Box>& boxes,
                  BoxOrigin origin);

/// Slack allowed when checking that an initial box lies inside the image, in pixels: box files
/// are rounded to 1/100 px and some datasets' boxes touch the border by a fraction of a pixel.
constexpr double kInsideImageSlackPx = 0.5;

/// Throws InvalidBox (naming `file`:`line`) unless the box lies inside a width x height image,
/// within kInsideImageSlackPx. Used for the box that initialises the tracker.
void checkBoxInsideImage(const tracking::Box& box, int width, int height,
                         const std::string& file, int line);
/// Throws InvalidBox unless the box overlaps a width x height image at all. Used for the
/// ground truth of later frames, where a target may be partly out of view.
void checkBoxOverlapsImage(const tracking::Box& box, int width, int height,
                           const std::string& file, int line);

}  // namespace endoservo::evaluation
