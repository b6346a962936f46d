#include "tracker_service.hpp"

#include <cmath>

#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/frame_codec.hpp"

namespace endoservo::trackd {

using endoservo_lcm::tip_track_t;

ServiceOptions ServiceOptions::fromConfig(const core::ConfigNode& t) {
  t.checkOnlyKeys({"init_frame_history", "max_init_box_area_fraction"});
  ServiceOptions o;
  // 1 frame at least (the one being tracked); 1000 frames of 1024x1024 would be 1 GB.
  o.init_frame_history = t.getIntInRange("init_frame_history", 1, 1000);
  o.max_init_box_area_fraction = t.getInRange("max_init_box_area_fraction", 1e-6, 1.0);
  return o;
}

tracking::ImageView TrackerService::StoredFrame::view() const {
  return tracking::ImageView{pixels.data, pixels.cols, pixels.rows, pixels.step[0], format};
}

TrackerService::TrackerService(messaging::Bus& input, messaging::Bus& output,
                               const messaging::Channels& channels,
                               tracking::TrackerParams params, ServiceOptions options)
    : output_(output), channels_(channels), options_(std::move(options)),
      tracker_(std::move(params)) {
  input.subscribe<endoservo_lcm::frame_t>(
      channels_.frame,
      [this](const endoservo_lcm::frame_t& f, const messaging::ReceiveInfo&) { onFrame(f); });
  input.subscribe<endoservo_lcm::tracker_init_t>(
      channels_.tracker_init,
      [this](const endoservo_lcm::tracker_init_t& m, const messaging::ReceiveInfo&) { onInit(m); });
}

void TrackerService::onFrame(const endoservo_lcm::frame_t& frame) {
  ++stats_.frames;
  StoredFrame stored{frame.utime, frame.sequence, {}, tracking::PixelFormat::kGrey8};
  try {
    const messaging::DecodedFrame d = messaging::decodeFrame(frame);
    stored.pixels = d.mat().clone();  // raw frames view the message, which is reused
    stored.format = d.format();
  } catch (const messaging::InvalidMessage& e) {
    ++stats_.bad_frames;
    if (const uint64_t n = bad_frame_reports_.countAndCheck(core::monotonicUtime()))
      spdlog::warn("channel {}: {} frame(s) not decoded ({} in all): {}", channels_.frame, n,
                   bad_frame_reports_.total(), e.what());
    return;
  }
  // A different size or format from the tracked frames (camera switched): start over.
  if (!frames_.empty() && (frames_.back().pixels.size() != stored.pixels.size() ||
                           frames_.back().format != stored.format)) {
    spdlog::warn("frame {} is {}x{}, previous ones were {}x{}: tracker reset, waiting for a box",
                 frame.sequence, stored.pixels.cols, stored.pixels.rows, frames_.back().pixels.cols,
                 frames_.back().pixels.rows);
    frames_.clear();
    tracker_ = tracking::AsmsTracker(tracker_.params());
  }
  spdlog::debug("frame {} received", frame.sequence);
  frames_.push_back(std::move(stored));
  while (frames_.size() > static_cast<size_t>(options_.init_frame_history)) frames_.pop_front();
  const StoredFrame& f = frames_.back();

  if (pending_init_) {
    const endoservo_lcm::tracker_init_t init = *pending_init_;
    pending_init_.reset();
    if (!applyInit(init)) {
      // A later frame came first: the named one was lost (or skipped by the source).
      if (f.sequence > init.frame_sequence)
        refuseInit(init, "its frame never arrived (now at frame " + std::to_string(f.sequence) + ")");
      else
        pending_init_ = init;
    } else if (tracker_.initialised() && init.frame_sequence == f.sequence) {
      return;  // initialised on this very frame: its track is published
    }
  }

  if (options_.cli_box &&
      (options_.cli_init_sequence < 0 || options_.cli_init_sequence == f.sequence)) {
    const tracking::Box box = *options_.cli_box;
    options_.cli_box.reset();  // once
    if (initialiseAt(frames_.size() - 1, box, "--init-box")) return;
  }
  if (!tracker_.initialised()) {
    publishTrack(f, nullptr);
    return;
  }
  tracking::TrackResult r;
  try {
    r = tracker_.update(f.view());
  } catch (const tracking::TrackingError& e) {
    spdlog::error("frame {}: tracker failed: {}; waiting for a new box", f.sequence, e.what());
    tracker_ = tracking::AsmsTracker(tracker_.params());
    publishTrack(f, nullptr);
    return;
  }
  publishTrack(f, &r);
}

void TrackerService::refuseInit(const endoservo_lcm::tracker_init_t& init,
                                const std::string& why) {
  ++stats_.refused_inits;
  spdlog::error("channel {}: tracker_init for frame {} refused: {}", channels_.tracker_init,
                init.frame_sequence, why);
}

void TrackerService::onInit(const endoservo_lcm::tracker_init_t& init) {
  if (pending_init_) refuseInit(*pending_init_, "replaced by a newer tracker_init");
  pending_init_.reset();
  const bool ahead = init.frame_sequence >= 0 &&
                     (frames_.empty() || init.frame_sequence > frames_.back().sequence);
  if (ahead) {
    pending_init_ = init;  // its frame is still on the way
    return;
  }
  applyInit(init);
}

bool TrackerService::applyInit(const endoservo_lcm::tracker_init_t& init) {
  const tracking::Box box = lcm_convert::boxFromLcm(init);
  if (frames_.empty()) {
    refuseInit(init, "no frame received yet");
    return true;
  }
  size_t index = frames_.size() - 1;
  if (init.frame_sequence >= 0) {
    bool found = false;
    for (size_t i = 0; i < frames_.size(); ++i)
      if (frames_[i].sequence == init.frame_sequence) {
        index = i;
        found = true;
      }
    if (!found) {
      if (init.frame_sequence > frames_.back().sequence) return false;
      refuseInit(init, "that frame is not among the last " + std::to_string(frames_.size()) +
                           " (frames " + std::to_string(frames_.front().sequence) + ".." +
                           std::to_string(frames_.back().sequence) + ")");
      return true;
    }
  }
  const cv::Mat& px = frames_[index].pixels;
  const double area_fraction = box.width * box.height / (static_cast<double>(px.cols) * px.rows);
  if (area_fraction > options_.max_init_box_area_fraction) {
    refuseInit(init, fmt::format("box {:.0f}x{:.0f} px covers {:.0f} % of the frame (limit {:.0f} %)",
                                 box.width, box.height, area_fraction * 100.0,
                                 options_.max_init_box_area_fraction * 100.0));
    return true;
  }
  if (!initialiseAt(index, box, "tracker_init")) ++stats_.refused_inits;
  return true;
}

bool TrackerService::initialiseAt(size_t index, const tracking::Box& box,
                                  const std::string& origin) {
  tracking::AsmsTracker fresh(tracker_.params());
  try {
    fresh.init(frames_[index].view(), box);
  } catch (const tracking::TrackingError& e) {
    spdlog::error("{}: box ({:.1f}, {:.1f}) {:.1f}x{:.1f} on frame {} refused by the tracker: {}",
                  origin, box.left(), box.top(), box.width, box.height, frames_[index].sequence,
                  e.what());
    return false;
  }
  tracker_ = std::move(fresh);
  ++stats_.inits;
  spdlog::info("{}: tracker initialised on frame {} with box ({:.1f}, {:.1f}) {:.1f}x{:.1f}",
               origin, frames_[index].sequence, box.left(), box.top(), box.width, box.height);
  // The init frame's own track is the box itself; frames received since are tracked forward,
  // and only the newest one's track is published (the older ones were already answered).
  tracking::TrackResult r = tracker_.lastResult();
  for (size_t i = index + 1; i < frames_.size(); ++i) r = tracker_.update(frames_[i].view());
  publishTrack(frames_.back(), &r);
  return true;
}

void TrackerService::publishTrack(const StoredFrame& f, const tracking::TrackResult* r) {
  const int64_t now = core::wallUtime();
  const tip_track_t t = r == nullptr ? lcm_convert::notInitialisedTipTrack(now, f.utime, f.sequence)
                                     : lcm_convert::toTipTrack(*r, now, f.utime, f.sequence);
  output_.publish(channels_.tip_track, t);
  ++stats_.tracks;
}

}  // namespace endoservo::trackd
