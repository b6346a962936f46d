#include "endoservo/control/output_publisher.hpp"

#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::control {

namespace {
/// The publisher looks for a stop this often when nothing is queued.
constexpr int64_t kIdleWaitUs = 50'000;
}  // namespace

OutputPublisher::OutputPublisher(OutputSink& downstream, size_t capacity)
    : downstream_(downstream), queue_(capacity), thread_([this] { run(); }) {}

OutputPublisher::~OutputPublisher() {
  stop_ = true;
  wake_.post();
  thread_.join();
}

template <typename T>
void OutputPublisher::enqueue(Message::Kind kind, T Message::*field, const T& m) {
  const bool queued = queue_.pushWith([&](Message& slot) {
    slot.kind = kind;
    slot.*field = m;
  });
  if (!queued) {
    ++dropped_;
    return;
  }
  wake_.post();
}

void OutputPublisher::tipTrack(const endoservo_lcm::tip_track_t& m) { enqueue(Message::Kind::kTipTrack, &Message::tip_track, m); }
void OutputPublisher::axisCommand(const endoservo_lcm::axis_command_t& m) {
  enqueue(Message::Kind::kAxisCommand, &Message::axis_command, m);
}
void OutputPublisher::axisState(const endoservo_lcm::axis_state_t& m) { enqueue(Message::Kind::kAxisState, &Message::axis_state, m); }
void OutputPublisher::servoStatus(const endoservo_lcm::servo_status_t& m) {
  enqueue(Message::Kind::kServoStatus, &Message::servo_status, m);
}
void OutputPublisher::forceFeedback(const endoservo_lcm::force_feedback_t& m) {
  enqueue(Message::Kind::kForceFeedback, &Message::force_feedback, m);
}

void OutputPublisher::run() {
  while (!stop_) {
    wake_.waitUntil(core::monotonicUtime() + kIdleWaitUs);
    drain();
  }
  drain();
}

void OutputPublisher::drain() {
  while (Message* m = queue_.front()) {
    forward(*m);
    queue_.pop();
  }
}

void OutputPublisher::forward(const Message& m) {
  try {
    switch (m.kind) {
      case Message::Kind::kTipTrack: downstream_.tipTrack(m.tip_track); break;
      case Message::Kind::kAxisCommand: downstream_.axisCommand(m.axis_command); break;
      case Message::Kind::kAxisState: downstream_.axisState(m.axis_state); break;
      case Message::Kind::kServoStatus: downstream_.servoStatus(m.servo_status); break;
      case Message::Kind::kForceFeedback: downstream_.forceFeedback(m.force_feedback); break;
    }
    ++published_;
  } catch (const std::exception& e) {
    ++failed_;
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(core::monotonicUtime()))
      spdlog::error("output publisher: {} ({}x)", e.what(), n);
  }
}

}  // namespace endoservo::control
