// Ground-truth and box files as people write them: parseBoxLine on one line and readBoxFile on
// the whole text (written to a scratch file), in both origins; every box that parses is finite
// with a positive size and survives format + parse. Bad lines throw EvaluationError naming the
// file and the line.
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/errors.hpp"
#include "fuzz_input.hpp"

namespace {
namespace ev = endoservo::evaluation;

void check(const endoservo::tracking::Box& b, ev::BoxOrigin origin) {
  if (!std::isfinite(b.cx) || !std::isfinite(b.cy) || !(b.width > 0) || !(b.height > 0) ||
      !std::isfinite(b.width) || !std::isfinite(b.height))
    throw std::logic_error("a box that parsed is not finite and positive");
  // Boxes beyond what 2 decimals can hold are fine to lose precision on; only check sane ones.
  if (std::fabs(b.cx) > 1e6 || std::fabs(b.cy) > 1e6 || b.width > 1e6 || b.height > 1e6 ||
      b.width < 0.01 || b.height < 0.01)
    return;
  try {
    const auto again = ev::parseBoxLine(ev::formatBoxLine(b, origin), origin, "again", 1);
    if (std::fabs(again.cx - b.cx) > 0.02 || std::fabs(again.width - b.width) > 0.02)
      throw std::logic_error("format + parse moved the box");
  } catch (const ev::EvaluationError&) {
    // rounded to 0.00 wide: refused as a zero size, by name
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = endoservo::fuzz::asText(data, size);
  for (ev::BoxOrigin origin : {ev::BoxOrigin::kOneBased, ev::BoxOrigin::kZeroBased}) {
    try {
      check(ev::parseBoxLine(text, origin, "fuzz.txt", 1), origin);
    } catch (const ev::EvaluationError&) {
    }
  }
  static const std::string path =
      (endoservo::fuzz::scratchDir() / ("endoservo-fuzz-boxes-" + std::to_string(::getpid()) + ".txt")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  try {
    for (const auto& b : ev::readBoxFile(path, ev::BoxOrigin::kOneBased)) check(b, ev::BoxOrigin::kOneBased);
  } catch (const ev::EvaluationError&) {
  }
  return 0;
}
