#include "terminal_load.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/core/clock.hpp"
#include "endoservo/messaging/frame_codec.hpp"

namespace endoservo::bench {
namespace {

using Status = endoservo_lcm::servo_status_t;

/// After a stop the operator releases the dead-man this long, then holds it at least this long
/// (as the harness's operator does: releasing again at once would cut every resume short).
constexpr int64_t kReleaseUs = 20'000;
constexpr int64_t kHoldAfterReleaseUs = 300'000;
/// The operator presses the dead-man this long after the start (the drives are armed by then).
constexpr int64_t kDeadmanAfterUs = 1'000'000;

int64_t periodUs(double hz) { return static_cast<int64_t>(std::llround(1e6 / hz)); }

}  // namespace

LoadPublisher::LoadPublisher(const std::string& lcm_url, const messaging::Channels& channels,
                             const RecordedScene& scene, const LoadRates& rates, double max_seconds)
    : bus_(lcm_url), channels_(channels), rates_(rates) {
  messaging::FrameEncodeOptions jpeg;
  jpeg.encoding = messaging::FrameEncoding::kJpeg;
  for (size_t i = 0; i < scene.frames.size(); ++i) {
    frames_.emplace_back();
    messaging::encodeFrame(scene.frames[i], 0, static_cast<int64_t>(i), "bench_terminal", jpeg, frames_.back());
  }
  messaging::encodeFrame(scene.roadmap, 0, 0, "bench_terminal roadmap", jpeg, roadmap_.frame);
  roadmap_.pixel_spacing_mm = scene.pixel_spacing_mm;
  roadmap_.modality = endoservo_lcm::roadmap_t::MODALITY_FLUOROSCOPY;
  roadmap_.vessel_polarity = endoservo_lcm::roadmap_t::POLARITY_DARK;
  init_.frame_sequence = -1;
  init_.box_left_px = scene.init_box.x;
  init_.box_top_px = scene.init_box.y;
  init_.box_width_px = scene.init_box.width;
  init_.box_height_px = scene.init_box.height;
  target_.action = endoservo_lcm::target_t::ACTION_SET;
  target_.x_px = scene.target_px.x();
  target_.y_px = scene.target_px.y();
  target_.tolerance_px = scene.route.tolerancePx();
  target_.num_waypoints = 0;
  publish_utime_.assign(static_cast<size_t>(max_seconds * rates.frame_hz * 1.2) + 64, -1);
  bus_.subscribe<Status>(channels_.servo_status, [this](const Status& s, const auto&) {
    terminal_state_ = s.state;
    ++status_total_;
    if (s.state == Status::STATE_AUTO) ++status_auto_;
  });
}

LoadPublisher::~LoadPublisher() { stop(); }

void LoadPublisher::start() {
  start_utime_ = core::monotonicUtime();
  listener_ = std::thread([this] { listenLoop(); });
  publisher_ = std::thread([this] { publishLoop(); });
}

void LoadPublisher::stop() {
  stop_ = true;
  if (publisher_.joinable()) publisher_.join();
  if (listener_.joinable()) listener_.join();
}

int64_t LoadPublisher::framePublishedUtime(int64_t sequence) const {
  if (sequence < 0 || static_cast<size_t>(sequence) >= publish_utime_.size()) return -1;
  return publish_utime_[static_cast<size_t>(sequence)];
}

void LoadPublisher::listenLoop() {
  while (!stop_) bus_.handle(50);
}

void LoadPublisher::publishMaster(int64_t now) {
  if (terminal_state_ == Status::STATE_HOLD && now >= pressed_until_utime_) {
    release_until_utime_ = now + kReleaseUs;
    pressed_until_utime_ = release_until_utime_ + kHoldAfterReleaseUs;
    // The recording does not follow the commands, so the servo may give its route up (stalls):
    // the operator clicks the target again, and the advance starts anew.
    bus_.publish(channels_.target, target_);
  }
  endoservo_lcm::master_command_t m{};
  m.utime = core::wallUtime();
  m.sequence = master_sequence_++;
  m.deadman_pressed = now >= start_utime_ + kDeadmanAfterUs && now >= release_until_utime_;
  m.mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
  m.status = endoservo_lcm::master_command_t::STATUS_OK;
  bus_.publish(channels_.master_command, m);
}

void LoadPublisher::publishLoop() {
  int64_t next_frame = start_utime_, next_master = start_utime_, next_force = start_utime_, next_roadmap = start_utime_;
  int64_t sequence = 0, force_sequence = 0;
  size_t index = 0;
  int direction = 1;
  while (!stop_) {
    const int64_t now = core::monotonicUtime();
    if (now >= next_roadmap) {
      roadmap_.utime = roadmap_.frame.utime = core::wallUtime();
      roadmap_.sequence = roadmaps_published_;
      bus_.publish(channels_.roadmap, roadmap_);
      // The first target: clicked at once, while the terminal analyses the roadmap.
      if (roadmaps_published_++ == 0) bus_.publish(channels_.target, target_);
      next_roadmap += periodUs(1.0 / rates_.roadmap_every_s);
    }
    if (now >= next_master) {
      publishMaster(now);
      next_master += periodUs(rates_.master_hz);
    }
    if (now >= next_force) {
      endoservo_lcm::force_reading_t f{};
      f.utime = core::wallUtime();
      f.sequence = force_sequence++;
      f.proximal_force_n = 0.1;
      f.status = endoservo_lcm::force_reading_t::STATUS_OK;
      bus_.publish(channels_.force_reading, f);
      next_force += periodUs(rates_.force_hz);
    }
    if (now >= next_frame && static_cast<size_t>(sequence) < publish_utime_.size()) {
      endoservo_lcm::frame_t& f = frames_[index];
      f.utime = core::wallUtime();
      f.sequence = sequence;
      if (sequence == 0) {
        init_.utime = init_.frame_utime = f.utime;
        bus_.publish(channels_.tracker_init, init_);
      }
      publish_utime_[static_cast<size_t>(sequence)] = core::monotonicUtime();
      bus_.publish(channels_.frame, f);
      ++sequence;
      frames_published_ = sequence;
      // Ping-pong through the recording so that the tip moves smoothly.
      if (index + 1 >= frames_.size()) direction = -1;
      if (index == 0) direction = 1;
      index = static_cast<size_t>(static_cast<int64_t>(index) + direction);
      next_frame += periodUs(rates_.frame_hz);
    }
    core::sleepUntilMonotonic(std::min({next_frame, next_master, next_force, next_roadmap}));
  }
}

CanListener::CanListener(std::unique_ptr<can::InProcessBus::Endpoint> endpoint, uint32_t heartbeat_id,
                         uint32_t rpdo_id, int64_t heartbeat_lost_after_us)
    : endpoint_(std::move(endpoint)), heartbeat_id_(heartbeat_id), rpdo_id_(rpdo_id),
      lost_after_us_(heartbeat_lost_after_us) {
  rpdo_utime_.reserve(1 << 20);
  thread_ = std::thread([this] {
    int64_t last_heartbeat = -1;
    while (!stop_) {
      const auto f = endpoint_->receive(std::chrono::milliseconds(20));
      if (!f || f->error) continue;
      // The frame's time on the bus is the bus's stamp (the in-process bus stamps each frame as
      // it broadcasts it, as the kernel stamps a SocketCAN frame on reception), in wall-clock
      // time: on the monotonic clock by the two clocks' offset now. When this thread got to
      // the frame is not the bus's business (under the hogs it may wait a scheduler slice).
      const int64_t t = f->timestamp_utime > 0
                            ? f->timestamp_utime - (core::wallUtime() - core::monotonicUtime())
                            : core::monotonicUtime();
      if (f->id == heartbeat_id_) {
        if (last_heartbeat >= 0) {
          const int64_t gap = t - last_heartbeat;
          longest_gap_us_ = std::max<int64_t>(longest_gap_us_, gap);
          if (gap > lost_after_us_) ++losses_;
        }
        last_heartbeat = t;
      } else if (f->id == rpdo_id_) {
        std::lock_guard<std::mutex> lock(mutex_);
        rpdo_utime_.push_back(t);
      }
    }
  });
}

CanListener::~CanListener() { stop(); }

void CanListener::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

int64_t CanListener::firstRpdoAtOrAfter(int64_t utime) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = std::lower_bound(rpdo_utime_.begin(), rpdo_utime_.end(), utime);
  return it == rpdo_utime_.end() ? -1 : *it;
}

}  // namespace endoservo::bench
