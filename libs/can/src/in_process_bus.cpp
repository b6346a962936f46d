#include "endoservo/can/in_process_bus.hpp"

#include <algorithm>
#include <vector>

#include "endoservo/can/error_frame.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::can {

struct InProcessBus::Queue {
  std::string name;  // "inproc/master"
  FilterSet filters;
  std::size_t capacity = kInProcessQueueCapacity;

  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<Frame> frames;
  uint64_t dropped = 0;
  bool bus_off = false;

  // Called by the medium with its own lock held; the order of locks is always medium, queue.
  void deliver(const Frame& frame) {
    if (!accepts(filters, frame)) return;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (frames.size() >= capacity) {
        ++dropped;
        return;
      }
      frames.push_back(frame);
    }
    arrived.notify_one();
  }
};

struct InProcessBus::Medium {
  std::string name;
  mutable std::mutex mutex;
  std::vector<std::weak_ptr<Queue>> queues;
  std::function<bool(const Frame&)> drop_rule;
  uint64_t carried = 0;

  // Puts `frame` on the bus: every queue except `sender`'s (nullptr: injected from outside).
  void broadcast(Frame frame, const Queue* sender) {
    frame.timestamp_utime = core::wallUtime();
    std::lock_guard<std::mutex> lock(mutex);
    if (drop_rule && drop_rule(frame)) return;
    ++carried;
    for (auto it = queues.begin(); it != queues.end();) {
      auto queue = it->lock();
      if (!queue) {
        it = queues.erase(it);
        continue;
      }
      if (queue.get() != sender) queue->deliver(frame);
      ++it;
    }
  }
};

InProcessBus::InProcessBus(std::string name) : medium_(std::make_shared<Medium>()) {
  medium_->name = std::move(name);
}

InProcessBus::~InProcessBus() = default;

std::unique_ptr<InProcessBus::Endpoint> InProcessBus::connect(const std::string& endpoint_name,
                                                              FilterSet filters,
                                                              std::size_t queue_capacity) {
  auto queue = std::make_shared<Queue>();
  queue->name = medium_->name + "/" + endpoint_name;
  queue->filters = std::move(filters);
  queue->capacity = std::max<std::size_t>(queue_capacity, 1);
  {
    std::lock_guard<std::mutex> lock(medium_->mutex);
    medium_->queues.push_back(queue);
  }
  return std::unique_ptr<Endpoint>(new Endpoint(medium_, std::move(queue)));
}

void InProcessBus::inject(const Frame& frame) {
  validate(frame, medium_->name);
  medium_->broadcast(frame, nullptr);
}

void InProcessBus::setDropRule(std::function<bool(const Frame&)> rule) {
  std::lock_guard<std::mutex> lock(medium_->mutex);
  medium_->drop_rule = std::move(rule);
}

uint64_t InProcessBus::framesCarried() const {
  std::lock_guard<std::mutex> lock(medium_->mutex);
  return medium_->carried;
}

std::size_t InProcessBus::endpointCount() const {
  std::lock_guard<std::mutex> lock(medium_->mutex);
  return static_cast<std::size_t>(std::count_if(medium_->queues.begin(), medium_->queues.end(),
                                                [](const auto& q) { return !q.expired(); }));
}

InProcessBus::Endpoint::Endpoint(std::shared_ptr<Medium> medium, std::shared_ptr<Queue> queue)
    : medium_(std::move(medium)), queue_(std::move(queue)) {}

InProcessBus::Endpoint::~Endpoint() {
  // Unregister eagerly so that the medium stops copying frames for us.
  std::lock_guard<std::mutex> lock(medium_->mutex);
  auto& queues = medium_->queues;
  queues.erase(std::remove_if(queues.begin(), queues.end(),
                              [&](const auto& q) {
                                auto locked = q.lock();
                                return !locked || locked == queue_;
                              }),
               queues.end());
}

void InProcessBus::Endpoint::send(const Frame& frame, std::chrono::microseconds /*timeout*/) {
  validate(frame, queue_->name);
  {
    std::lock_guard<std::mutex> lock(queue_->mutex);
    if (queue_->bus_off) {
      throw BusOffError(Error::describe(queue_->name,
                                        "cannot send " + toString(frame) +
                                            ": bus-off latched (resetBusOff() clears it)",
                                        0),
                        queue_->name, 0);
    }
  }
  medium_->broadcast(frame, queue_.get());
}

std::optional<Frame> InProcessBus::Endpoint::receive(std::chrono::microseconds timeout) {
  std::unique_lock<std::mutex> lock(queue_->mutex);
  if (timeout.count() <= 0) {
    // A poll: no wait at all. wait_for(0) still makes a futex call whose deadline has passed,
    // a system call and often a context switch per poll (most of the CPU of a caller that
    // polls every tick, like the drives and the master in simulated time).
    if (queue_->frames.empty()) return std::nullopt;
  } else if (!queue_->arrived.wait_for(lock, timeout, [&] { return !queue_->frames.empty(); })) {
    return std::nullopt;
  }
  Frame frame = queue_->frames.front();
  queue_->frames.pop_front();
  if (frame.error && decodeErrorFrame(frame).bus_off) queue_->bus_off = true;
  return frame;
}

std::string InProcessBus::Endpoint::name() const { return queue_->name; }

bool InProcessBus::Endpoint::busOffLatched() const {
  std::lock_guard<std::mutex> lock(queue_->mutex);
  return queue_->bus_off;
}

void InProcessBus::Endpoint::resetBusOff() {
  std::lock_guard<std::mutex> lock(queue_->mutex);
  queue_->bus_off = false;
}

uint64_t InProcessBus::Endpoint::droppedFrameCount() const {
  std::lock_guard<std::mutex> lock(queue_->mutex);
  return queue_->dropped;
}

}  // namespace endoservo::can
