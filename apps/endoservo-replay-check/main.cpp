// endoservo-replay-check: a regression check of the tracker. Replays the frames of a log
// through the tracker service (in-process, as fast as possible, deterministic) and compares its
// tip tracks, frame by frame, with the tip tracks recorded in another log; prints the largest
// deviation. With --actual instead of --frames it compares two recorded logs of tip tracks.
//
//   endoservo-replay-check --frames tests/data/session.lcmlog
//                          --expected tests/data/session_tracks.lcmlog
//   endoservo-replay-check --actual captured.lcmlog --expected tests/data/session_tracks.lcmlog
//
// Exit status: 0 every expected frame has a track within the tolerance (centre and size) and
// the same status and status text; 1 otherwise; 3 on an error (unreadable log, bad config), named.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "tracker_service.hpp"

namespace {

using namespace endoservo;
using Tracks = std::map<int64_t, endoservo_lcm::tip_track_t>;  // by frame sequence; last wins

std::string fileUrl(const std::string& path) { return "file://" + path + "?speed=0"; }

/// Reads a whole log through `bus` until its end.
void readToEnd(messaging::Bus& bus, const std::string& path) {
  for (;;) {
    const auto r = bus.handle(5000);
    if (r == messaging::Bus::HandleResult::kEndOfInput) return;
    if (r == messaging::Bus::HandleResult::kTimeout)
      throw messaging::MessagingError("log " + path + ": no event for 5 s before its end");
  }
}

Tracks recordedTracks(const std::string& path, const std::string& channel) {
  messaging::Bus bus(fileUrl(path));
  Tracks tracks;
  const messaging::Bus::SubscriptionId id = bus.subscribe<endoservo_lcm::tip_track_t>(
      channel, [&](const endoservo_lcm::tip_track_t& t, const messaging::ReceiveInfo&) {
        tracks[t.frame_sequence] = t;
      });
  readToEnd(bus, path);
  const messaging::SubscriptionStats stats = bus.stats(id);
  // A log whose tracks are all refused (one recorded before tip_track_t changed, say) is an
  // error that says why, not an empty comparison.
  if (tracks.empty() && stats.dropped > 0)
    throw messaging::MessagingError("log " + path + ": all " + std::to_string(stats.dropped) +
                                    " tip tracks on channel " + channel + " refused: " +
                                    stats.last_problem);
  if (stats.dropped > 0)
    spdlog::warn("{}: {} malformed tip track(s) dropped: {}", path, stats.dropped, stats.last_problem);
  return tracks;
}

struct Truth {
  double x_px, y_px;
};

Tracks trackedTracks(const std::string& path, const messaging::Channels& channels,
                     const tracking::TrackerParams& params, const trackd::ServiceOptions& options,
                     std::map<int64_t, Truth>& truth) {
  messaging::Bus input(fileUrl(path));
  messaging::Bus output("memq://");  // in-process: the service's tracks come straight back
  Tracks tracks;
  output.subscribe<endoservo_lcm::tip_track_t>(
      channels.tip_track, [&](const endoservo_lcm::tip_track_t& t, const messaging::ReceiveInfo&) {
        tracks[t.frame_sequence] = t;
      });
  input.subscribe<endoservo_lcm::tip_truth_t>(
      channels.tip_truth, [&](const endoservo_lcm::tip_truth_t& t, const messaging::ReceiveInfo&) {
        truth[t.frame_sequence] = Truth{t.tip_x_px, t.tip_y_px};
      });
  trackd::TrackerService service(input, output, channels, params, options);
  for (;;) {
    const auto r = input.handle(5000);
    while (output.handle(0) == messaging::Bus::HandleResult::kHandled) {
    }
    if (r == messaging::Bus::HandleResult::kEndOfInput) break;
    if (r == messaging::Bus::HandleResult::kTimeout)
      throw messaging::MessagingError("log " + path + ": no event for 5 s before its end");
  }
  const auto& s = service.stats();
  spdlog::info("{}: {} frames tracked, {} inits, {} refused, {} dropped", path, s.frames, s.inits,
               s.refused_inits, input.droppedTotal() + s.bad_frames);
  return tracks;
}

struct Options {
  std::string frames, actual, expected;
  double tolerance_px = 1.0;
  std::string config = core::defaultConfigPath("messaging.yaml");
  std::string tracker_config = core::defaultConfigPath("tracker.yaml");
  std::vector<std::string> overrides;
  std::string init_box;
  int64_t init_frame = -1;
  std::string log_level = "warn";
};

int run(const Options& o) {
  core::ConfigDocument mdoc = core::ConfigDocument::load(o.config);
  core::ConfigDocument tdoc = core::ConfigDocument::load(o.tracker_config);
  endoservo::core::applyOverrides({&tdoc, &mdoc}, o.overrides);
  const auto mcfg = messaging::MessagingConfig::fromConfig(mdoc.section("messaging"));

  const Tracks expected = recordedTracks(o.expected, mcfg.channels.tip_track);
  if (expected.empty())
    throw messaging::MessagingError(o.expected + ": no tip tracks on channel " +
                                    mcfg.channels.tip_track);
  std::map<int64_t, Truth> truth;
  Tracks actual;
  if (!o.frames.empty()) {
    auto options = trackd::ServiceOptions::fromConfig(mdoc.section("trackd"));
    if (!o.init_box.empty()) {
      options.cli_box = evaluation::parseBoxLine(o.init_box, evaluation::BoxOrigin::kZeroBased,
                                                 "--init-box", 1);
      options.cli_init_sequence = o.init_frame;
    }
    actual = trackedTracks(o.frames, mcfg.channels,
                           tracking::TrackerParams::fromConfig(tdoc.section("tracker")), options,
                           truth);
  } else {
    actual = recordedTracks(o.actual, mcfg.channels.tip_track);
  }

  double worst_centre = 0.0, worst_size = 0.0;
  int64_t worst_centre_frame = -1, worst_size_frame = -1;
  int missing = 0, status_differs = 0, text_differs = 0, compared = 0;
  for (const auto& [seq, e] : expected) {
    const auto it = actual.find(seq);
    if (it == actual.end()) {
      if (missing++ < 5) std::printf("frame %lld: no tip track\n", static_cast<long long>(seq));
      continue;
    }
    const auto& a = it->second;
    ++compared;
    if (a.status != e.status) {
      if (status_differs++ < 5)
        std::printf("frame %lld: status %d (%s), expected %d (%s)\n", static_cast<long long>(seq),
                    a.status, a.status_text.c_str(), e.status, e.status_text.c_str());
      continue;
    }
    // The same status for another reason (a fix found another way, another refusal) is a
    // change of the tracker's behaviour as well.
    if (a.status_text != e.status_text) {
      if (text_differs++ < 5)
        std::printf("frame %lld: status %d says \"%s\", expected \"%s\"\n",
                    static_cast<long long>(seq), a.status, a.status_text.c_str(),
                    e.status_text.c_str());
    }
    if (e.status == endoservo_lcm::tip_track_t::STATUS_NOT_INITIALISED) continue;
    const double centre = std::hypot(a.centre_x_px - e.centre_x_px, a.centre_y_px - e.centre_y_px);
    const double size = std::max(std::fabs(a.box_width_px - e.box_width_px),
                                 std::fabs(a.box_height_px - e.box_height_px));
    if (centre > worst_centre) worst_centre = centre, worst_centre_frame = seq;
    if (size > worst_size) worst_size = size, worst_size_frame = seq;
  }
  const size_t extra = actual.size() > static_cast<size_t>(compared)
                           ? actual.size() - static_cast<size_t>(compared) : 0;
  std::printf("compared %d of %zu expected frames (%d missing, %zu extra, status differs on %d, "
              "status text on %d)\n",
              compared, expected.size(), missing, extra, status_differs, text_differs);
  auto frameText = [](int64_t seq) {
    return seq < 0 ? std::string("none differs") : "frame " + std::to_string(seq);
  };
  std::printf("largest centre deviation %.3f px (%s), largest size deviation %.3f px (%s)\n",
              worst_centre, frameText(worst_centre_frame).c_str(), worst_size,
              frameText(worst_size_frame).c_str());
  if (!truth.empty()) {
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (const auto& [seq, t] : truth) {
      const auto it = actual.find(seq);
      if (it == actual.end() || it->second.status == endoservo_lcm::tip_track_t::STATUS_NOT_INITIALISED)
        continue;
      const double err = std::hypot(it->second.centre_x_px - t.x_px, it->second.centre_y_px - t.y_px);
      sum += err;
      worst = std::max(worst, err);
      ++n;
    }
    if (n > 0)
      std::printf("against the recorded tip truth: mean error %.2f px, largest %.2f px (%d frames)\n",
                  sum / n, worst, n);
  }
  const bool pass = missing == 0 && status_differs == 0 && text_differs == 0 && worst_centre <= o.tolerance_px &&
                    worst_size <= o.tolerance_px;
  std::printf("%s (tolerance %.3f px)\n", pass ? "PASS" : "FAIL", o.tolerance_px);
  return pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Replays a log's frames through the tracker (or reads a log's tip tracks) and "
               "compares the tip tracks frame by frame with those of another log."};
  auto* src = app.add_option_group("input", "what to compare (exactly one)");
  src->add_option("--frames", o.frames, "log with frames (and tracker_init): track them now")
      ->check(CLI::ExistingFile);
  src->add_option("--actual", o.actual, "log with tip tracks recorded from a run")
      ->check(CLI::ExistingFile);
  src->require_option(1);
  app.add_option("--expected", o.expected, "log with the expected tip tracks")
      ->required()->check(CLI::ExistingFile);
  app.add_option("--tolerance-px", o.tolerance_px, "largest deviation allowed, px")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--config", o.config, "messaging config file")->capture_default_str();
  app.add_option("--tracker-config", o.tracker_config, "tracker config file")->capture_default_str();
  app.add_option("--set", o.overrides, "override a config value (tracker.KEY=VALUE, ...)");
  app.add_option("--init-box", o.init_box, "with --frames: initial box x,y,w,h (0-based px)");
  app.add_option("--init-frame", o.init_frame, "frame number --init-box applies to");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging("endoservo-replay-check", o.log_level);
    return run(o);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 3;
  }
}
