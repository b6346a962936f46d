#pragma once
// The loop's outgoing messages off the control thread: the loop writes into a bounded queue
// (this is its OutputSink) and never waits; a thread of normal priority hands each message on
// to the downstream sink (LcmSink: encoding and the UDP send). A full queue drops the message
// and counts it: a publisher that cannot keep up must not hold the drives' heartbeat back.
#include <atomic>
#include <cstdint>
#include <thread>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/handoff.hpp"

namespace endoservo::control {

class OutputPublisher : public OutputSink {
 public:
  /// Room for this many messages: 20 control periods' worth (a tip track, an axis command, an
  /// axis state and a force feedback each, a status every tenth), 100 ms at 5 ms.
  static constexpr size_t kDefaultCapacity = 128;

  /// Starts the publishing thread; `downstream` must outlive this object.
  explicit OutputPublisher(OutputSink& downstream, size_t capacity = kDefaultCapacity);
  /// Publishes what is queued, then stops the thread.
  ~OutputPublisher() override;
  OutputPublisher(const OutputPublisher&) = delete;
  OutputPublisher& operator=(const OutputPublisher&) = delete;

  // One producer thread (the control thread): each queues a copy and returns at once.
  void tipTrack(const endoservo_lcm::tip_track_t& m) override;
  void axisCommand(const endoservo_lcm::axis_command_t& m) override;
  void axisState(const endoservo_lcm::axis_state_t& m) override;
  void servoStatus(const endoservo_lcm::servo_status_t& m) override;
  void forceFeedback(const endoservo_lcm::force_feedback_t& m) override;

  /// Messages dropped because the queue was full; messages that the downstream sink refused
  /// (it threw: logged with why).
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t failed() const { return failed_.load(); }
  uint64_t published() const { return published_.load(); }

 private:
  /// One queued message, written in place into its slot: every kind has its own field, so
  /// that a slot's strings keep their capacity from one message of a kind to the next.
  struct Message {
    enum class Kind { kTipTrack, kAxisCommand, kAxisState, kServoStatus, kForceFeedback } kind = Kind::kTipTrack;
    endoservo_lcm::tip_track_t tip_track{};
    endoservo_lcm::axis_command_t axis_command{};
    endoservo_lcm::axis_state_t axis_state{};
    endoservo_lcm::servo_status_t servo_status{};
    endoservo_lcm::force_feedback_t force_feedback{};
  };
  template <typename T>
  void enqueue(Message::Kind kind, T Message::*field, const T& m);
  void run();
  void drain();
  void forward(const Message& m);

  OutputSink& downstream_;
  BoundedQueue<Message> queue_;
  Wakeup wake_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> dropped_{0}, failed_{0}, published_{0};
  std::thread thread_;
};

}  // namespace endoservo::control
