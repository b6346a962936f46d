#pragma once
// The inputs of a procedure at the robot's rates, over LCM, for a timing benchmark of the
// terminal: 1024x1024 JPEG frames at 30 fps, master commands at 200 Hz (the operator holding
// the dead-man and asking for auto, and after a hold releasing it for a moment and pressing it
// again), force readings at 100 Hz and a 1024x1024 roadmap every 5 s; and a listener on the
// slave's CAN bus that times the terminal's heartbeat and its velocity RPDOs.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "recorded_scene.hpp"

namespace endoservo::bench {

struct LoadRates {
  double frame_hz = 30.0;
  double master_hz = 200.0;
  double force_hz = 100.0;
  double roadmap_every_s = 5.0;
};

class LoadPublisher {
 public:
  /// Encodes the scene's frames and roadmap (JPEG) beforehand; `max_seconds` sizes the record of
  /// publish times so that nothing allocates while publishing.
  LoadPublisher(const std::string& lcm_url, const messaging::Channels& channels, const RecordedScene& scene,
                const LoadRates& rates, double max_seconds);
  ~LoadPublisher();
  /// Publishes until stop(); the first frame carries the tracker's init, the target follows the
  /// first roadmap at once (so that it arrives while the roadmap is analysed).
  void start();
  void stop();
  /// Monotonic utime at which frame `sequence` was published (-1 if it was not).
  int64_t framePublishedUtime(int64_t sequence) const;
  int64_t framesPublished() const { return frames_published_; }
  int64_t roadmapsPublished() const { return roadmaps_published_; }
  /// Periods the terminal reported in auto / in all, from its servo_status messages.
  int64_t statusInAuto() const { return status_auto_; }
  int64_t statusTotal() const { return status_total_; }

 private:
  void publishLoop();
  void listenLoop();
  void publishMaster(int64_t now_utime);

  messaging::Bus bus_;
  messaging::Channels channels_;
  LoadRates rates_;
  std::vector<endoservo_lcm::frame_t> frames_;
  endoservo_lcm::roadmap_t roadmap_{};
  endoservo_lcm::tracker_init_t init_{};
  endoservo_lcm::target_t target_{};
  std::vector<int64_t> publish_utime_;
  std::atomic<int64_t> frames_published_{0};
  std::atomic<int64_t> roadmaps_published_{0};
  std::atomic<int> terminal_state_{-1};  ///< the latest servo_status state
  std::atomic<int64_t> status_auto_{0}, status_total_{0};
  int64_t release_until_utime_ = 0, pressed_until_utime_ = 0, start_utime_ = 0, master_sequence_ = 0;
  std::atomic<bool> stop_{false};
  std::thread publisher_, listener_;
};

/// Times the terminal's heartbeat and the push-pull drive's RPDO1 on the slave's CAN bus, each at the
/// bus's own stamp of the frame (its time on the bus).
class CanListener {
 public:
  CanListener(std::unique_ptr<can::InProcessBus::Endpoint> endpoint, uint32_t heartbeat_id, uint32_t rpdo_id,
              int64_t heartbeat_lost_after_us);
  ~CanListener();
  void stop();
  /// Gaps between heartbeats longer than the drives' consumer time: each is a lost heartbeat.
  int64_t heartbeatLosses() const { return losses_; }
  double longestHeartbeatGapMs() const { return longest_gap_us_ / 1000.0; }
  /// The first RPDO1 sent at or after `utime` (monotonic), or -1.
  int64_t firstRpdoAtOrAfter(int64_t utime) const;

 private:
  std::unique_ptr<can::InProcessBus::Endpoint> endpoint_;
  uint32_t heartbeat_id_, rpdo_id_;
  int64_t lost_after_us_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> losses_{0}, longest_gap_us_{0};
  mutable std::mutex mutex_;
  std::vector<int64_t> rpdo_utime_;
  std::thread thread_;
};

}  // namespace endoservo::bench
