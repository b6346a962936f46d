// The config loader with --set overrides: YAML text (up to a line "--set"), then one override
// per line, applied with core::applyOverrides, then the readers of every config section the
// fuzz build links (supervisor limits, tracker, axes with the CANopen master's, messaging).
// Any mistake must come back as core::Error (ConfigError names file, key and line; the
// readers' own errors name the value); a YAML::Exception or std:: exception escaping is a
// finding, as is a reader that accepts a non-finite limit.
#include <cmath>
#include <stdexcept>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/supervisor/supervisor.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "fuzz_input.hpp"

namespace {
namespace core = endoservo::core;

template <typename F>
void read(F f) {
  try {
    f();
  } catch (const core::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input = endoservo::fuzz::asText(data, size);
  const size_t split = input.find("\n--set\n");
  const std::string yaml = input.substr(0, split);
  std::vector<std::string> overrides;
  if (split != std::string::npos) {
    std::string rest = input.substr(split + 7);
    for (size_t pos = 0; pos <= rest.size();) {
      const size_t nl = std::min(rest.find('\n', pos), rest.size());
      overrides.push_back(rest.substr(pos, nl - pos));
      pos = nl + 1;
    }
  }
  try {
    core::ConfigDocument doc = core::ConfigDocument::parse(yaml, "fuzz.yaml");
    core::applyOverrides({&doc}, overrides);
    const core::ConfigNode root = doc.root();
    if (root.has("supervisor"))
      read([&] {
        const auto l = endoservo::supervisor::Limits::fromConfig(doc.section("supervisor"));
        l.validate();
        if (!std::isfinite(l.force_hard_limit_n) || !std::isfinite(l.max_push_mm_s))
          throw std::logic_error("supervisor limits accepted a non-finite value");
      });
    if (root.has("tracker"))
      read([&] { endoservo::tracking::TrackerParams::fromConfig(doc.section("tracker")).validate(); });
    if (root.has("canopen")) read([&] { (void)endoservo::axes::AxesConfig::fromConfig(doc); });
    if (root.has("messaging"))
      read([&] { (void)endoservo::messaging::MessagingConfig::fromConfig(doc.section("messaging")); });
    for (const std::string& key : root.keys()) read([&] { (void)root.section(key).keys(); });
  } catch (const core::Error&) {
  }
  return 0;
}
