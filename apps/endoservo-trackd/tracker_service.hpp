#pragma once
// The tracker as a service: frames in, tip tracks out. Kept apart from main() so the tests
// drive it over memq:// and file:// without processes.
//
// Every valid frame gets one tip_track_t: STATUS_NOT_INITIALISED until a box is known, then the
// ASMS tracker's result. The box comes from the command line (applied to the first frame, or to
// a given frame number) or from a tracker_init_t message naming the frame it was drawn on: the
// service keeps the last few frames, initialises on that one and tracks forward through the
// frames received since, so the operator's reaction time does not lose the target. Over UDP a
// tracker_init can overtake the frame it names (separate datagrams, received by another
// process's thread); such an init waits for that frame and applies when it arrives.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "endoservo/core/log.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/tracking/asms_tracker.hpp"

namespace endoservo::trackd {

struct ServiceOptions {
  /// Frames kept for tracker_init messages that name an earlier frame, count (>= 1).
  int init_frame_history = 60;
  /// A tracker_init box larger than this share of the frame is refused (a mis-drag).
  double max_init_box_area_fraction = 0.25;
  /// Box from the command line, applied to frame `cli_init_sequence` (-1 = the first frame).
  std::optional<tracking::Box> cli_box;
  int64_t cli_init_sequence = -1;

  /// Reads the `trackd:` section of config/messaging.yaml.
  static ServiceOptions fromConfig(const core::ConfigNode& trackd_section);
};

struct ServiceStats {
  uint64_t frames = 0;          ///< frames received
  uint64_t tracks = 0;          ///< tip tracks published
  uint64_t inits = 0;           ///< (re)initialisations
  uint64_t refused_inits = 0;   ///< tracker_init messages refused (frame unknown, bad box)
  uint64_t bad_frames = 0;      ///< frames that did not decode (JPEG errors)
};

class TrackerService {
 public:
  /// Subscribes frames and tracker_init on `input`, publishes tip tracks on `output` (may be
  /// the same bus). Both buses must outlive the service.
  TrackerService(messaging::Bus& input, messaging::Bus& output,
                 const messaging::Channels& channels, tracking::TrackerParams params,
                 ServiceOptions options);

  const ServiceStats& stats() const { return stats_; }
  bool initialised() const { return tracker_.initialised(); }

 private:
  struct StoredFrame {
    int64_t utime;
    int64_t sequence;
    cv::Mat pixels;  // owned copy
    tracking::PixelFormat format;
    tracking::ImageView view() const;
  };

  void onFrame(const endoservo_lcm::frame_t& frame);
  /// Applies `init` if its frame is stored; returns false if that frame has not arrived yet.
  bool applyInit(const endoservo_lcm::tracker_init_t& init);
  void refuseInit(const endoservo_lcm::tracker_init_t& init, const std::string& why);
  void onInit(const endoservo_lcm::tracker_init_t& init);
  /// Initialises on `frames_[index]`, then tracks the later stored frames. False (logged) if
  /// the tracker refused the box.
  bool initialiseAt(size_t index, const tracking::Box& box, const std::string& origin);
  void publishTrack(const StoredFrame& f, const tracking::TrackResult* result);

  messaging::Bus& output_;
  messaging::Channels channels_;
  ServiceOptions options_;
  tracking::AsmsTracker tracker_;
  std::deque<StoredFrame> frames_;
  std::optional<endoservo_lcm::tracker_init_t> pending_init_;  // names a frame not yet here
  ServiceStats stats_;
  core::RateLimitedCounter bad_frame_reports_;
};

}  // namespace endoservo::trackd
