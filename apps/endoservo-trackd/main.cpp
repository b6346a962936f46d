// endoservo-trackd: the ASMS tip tracker as a service. Subscribes to frames, publishes one tip
// track per frame; initialised from --init-box or from a tracker_init message (the box the
// operator drew on a frame).
//
//   endoservo-trackd --init-box 120,80,24,24                    # live, on the configured URL
//   endoservo-trackd --input-url 'file://session.lcmlog?speed=0'
//                    --output-url 'file://tracks.lcmlog?mode=w'  # a log, as fast as possible
//
// It stops at the end of a file:// input, on SIGINT/SIGTERM, or (--exit-after-idle-s) when the
// frames stop. Exit status 0, 1 on an error
// (named), 2 for a bad command line.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "tracker_service.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct Options {
  std::string config = endoservo::core::defaultConfigPath("messaging.yaml");
  std::string tracker_config = endoservo::core::defaultConfigPath("tracker.yaml");
  std::vector<std::string> overrides;
  std::string init_box;
  int64_t init_frame = -1;
  std::string input_url, output_url;
  double exit_after_idle_s = 0.0;
  std::string log_level = "info";
};

int run(const Options& o) {
  using namespace endoservo;
  core::ConfigDocument mdoc = core::ConfigDocument::load(o.config);
  core::ConfigDocument tdoc = core::ConfigDocument::load(o.tracker_config);
  endoservo::core::applyOverrides({&tdoc, &mdoc}, o.overrides);
  const auto mcfg = messaging::MessagingConfig::fromConfig(mdoc.section("messaging"));
  auto options = trackd::ServiceOptions::fromConfig(mdoc.section("trackd"));
  const auto params = tracking::TrackerParams::fromConfig(tdoc.section("tracker"));
  if (!o.init_box.empty()) {
    options.cli_box = evaluation::parseBoxLine(o.init_box, evaluation::BoxOrigin::kZeroBased,
                                               "--init-box", 1);
    options.cli_init_sequence = o.init_frame;
  }

  const std::string in_url = o.input_url.empty() ? mcfg.lcm_url : o.input_url;
  messaging::Bus input(in_url);
  std::unique_ptr<messaging::Bus> separate_output;
  if (!o.output_url.empty() && o.output_url != in_url)
    separate_output = std::make_unique<messaging::Bus>(o.output_url);
  messaging::Bus& output = separate_output ? *separate_output : input;

  trackd::TrackerService service(input, output, mcfg.channels, params, options);
  spdlog::info("tracking frames of {} on '{}', tip tracks to {} on '{}'{}", mcfg.channels.frame,
               input.url(), mcfg.channels.tip_track, output.url(),
               o.init_box.empty() ? ", waiting for a tracker_init" : "");
  int64_t next_report = core::monotonicUtime() + 10'000'000;
  int64_t last_frame_utime = 0;
  uint64_t frames_seen = 0;
  const auto idle_limit_us = static_cast<int64_t>(o.exit_after_idle_s * 1e6);
  while (!g_stop) {
    if (input.handle(100) == messaging::Bus::HandleResult::kEndOfInput) break;
    const int64_t now = core::monotonicUtime();
    if (service.stats().frames != frames_seen) {
      frames_seen = service.stats().frames;
      last_frame_utime = now;
    }
    if (idle_limit_us > 0 && frames_seen > 0 && now - last_frame_utime > idle_limit_us) {
      spdlog::info("no frame for {} s: stopping", o.exit_after_idle_s);
      break;
    }
    if (now >= next_report) {
      next_report = now + 10'000'000;  // a line every 10 s shows the service is alive
      const auto& s = service.stats();
      spdlog::info("{} frames, {} tracks, {} inits, {} refused, {} dropped", s.frames, s.tracks,
                   s.inits, s.refused_inits, input.droppedTotal() + s.bad_frames);
    }
  }
  const auto& s = service.stats();
  spdlog::info("done: {} frames, {} tracks, {} inits ({} refused), {} messages dropped", s.frames,
               s.tracks, s.inits, s.refused_inits, input.droppedTotal() + s.bad_frames);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"The ASMS tip tracker as an LCM service: frames in, tip tracks out."};
  app.add_option("--config", o.config, "messaging config file")->capture_default_str();
  app.add_option("--tracker-config", o.tracker_config, "tracker config file")->capture_default_str();
  app.add_option("--set", o.overrides,
                 "override a config value (repeatable): tracker.KEY=VALUE goes to the tracker "
                 "config, anything else (messaging.*, trackd.*) to the messaging config");
  app.add_option("--init-box", o.init_box,
                 "initial box x,y,w,h (0-based px: top-left corner and size)");
  app.add_option("--init-frame", o.init_frame,
                 "sequence number of the frame --init-box applies to (default: the first)");
  app.add_option("--input-url", o.input_url, "LCM URL to read frames from (default: config)");
  app.add_option("--output-url", o.output_url, "LCM URL to publish tip tracks on (default: input)");
  app.add_option("--exit-after-idle-s", o.exit_after_idle_s,
                 "stop when no frame arrived for this long after the first one (0 = never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    endoservo::core::setupLogging("endoservo-trackd", o.log_level);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    return run(o);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
