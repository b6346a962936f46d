#pragma once
// A thin typed layer over lcm::LCM for the project's messages (endoservo_lcm types):
//   - publish(channel, msg): the message is checked first (NaN, sizes, enumerations); a bad one
//     throws InvalidMessage, so nothing invalid ever leaves a process.
//   - subscribe<T>(channel, handler): every received message is checked on the wire (every
//     length against the bytes actually received, before lcm-gen's decode runs), decoded, and
//     checked for content; a bad one is counted, reported at most once per second per channel
//     with the channel name and the reason, and dropped. The process keeps running.
//   - subscribeLatest(channel, Latest<T>&): keeps the latest value with its age.
//
//   endoservo::messaging::Bus bus(cfg.lcm_url);        // "" = $LCM_DEFAULT_URL or LCM default
//   bus.subscribe<endoservo_lcm::frame_t>(cfg.channels.frame,
//       [&](const endoservo_lcm::frame_t& f, const ReceiveInfo&) { ... });
//   while (running) bus.handle(100);
//
// Threads: publish() may be called from any thread; handle(), subscribe() and unsubscribe()
// from one thread only (LCM dispatches handlers inside handle()).
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/messaging/error.hpp"
#include "endoservo/messaging/latest.hpp"
#include "endoservo/messaging/validate.hpp"
#include "endoservo/messaging/wire_check.hpp"

namespace endoservo::messaging {

/// What LCM tells about a received message besides its content.
struct ReceiveInfo {
  const std::string& channel;
  int64_t recv_utime;  ///< when LCM received it, microseconds since the epoch (wall clock)
  size_t size_bytes;   ///< encoded size
};

/// Counts of one subscription.
struct SubscriptionStats {
  std::string channel;
  uint64_t received = 0;  ///< messages that reached the handler
  uint64_t dropped = 0;   ///< messages rejected (bad wire data, decode failure, bad content)
  std::string last_problem;  ///< why the last one was dropped, empty if none
};

namespace detail {
struct SubscriptionBase {
  explicit SubscriptionBase(std::string ch) : channel(std::move(ch)) {}
  virtual ~SubscriptionBase() = default;
  /// Checks, decodes and hands the message to the handler; returns why it was dropped, or ""
  /// if it was handled.
  virtual std::string dispatch(const void* data, size_t size, const ReceiveInfo& info) = 0;

  std::string channel;
  core::RateLimitedCounter drop_reports;  // once per second
  SubscriptionStats stats;
  void* lcm_subscription = nullptr;  // lcm::Subscription*, owned by lcm::LCM
  std::exception_ptr* handler_error = nullptr;  // where a throwing handler's exception goes
};

template <typename T>
struct TypedSubscription final : SubscriptionBase {
  TypedSubscription(std::string ch, std::function<void(const T&, const ReceiveInfo&)> h)
      : SubscriptionBase(std::move(ch)), handler(std::move(h)) {}
  std::string dispatch(const void* data, size_t size, const ReceiveInfo& info) override {
    std::string problem = checkWire<T>(data, size);
    if (!problem.empty()) return problem;
    // checkWire accepted it, so decode reads only within `size` and sizes are consistent.
    if (message.decode(data, 0, static_cast<int>(size)) < 0)
      return std::string("lcm decode failed on ") + WireLayoutOf<T>::get().type_name;
    problem = problemWith(message);
    if (!problem.empty()) return problem;
    handler(message, info);
    return {};
  }
  std::function<void(const T&, const ReceiveInfo&)> handler;
  T message;  // reused: a frame's pixel buffer is not reallocated for every frame
};
}  // namespace detail

class Bus {
 public:
  template <typename T>
  using Handler = std::function<void(const T&, const ReceiveInfo&)>;
  using SubscriptionId = int;
  enum class HandleResult {
    kHandled,     ///< at least one message was received (handled or dropped)
    kTimeout,     ///< nothing arrived within the timeout (or a signal interrupted the wait)
    kEndOfInput,  ///< a file:// log was read to its end
  };

  /// Connects to `url` ("" = $LCM_DEFAULT_URL, else LCM's default). Throws BusError naming the
  /// URL (e.g. no multicast route: "ip route add 224.0.0.0/4 dev lo" fixes it on loopback).
  explicit Bus(const std::string& url = "");
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// The URL in use (after the LCM_DEFAULT_URL / default resolution).
  const std::string& url() const { return url_; }

  /// Checks `msg` (InvalidMessage if bad), encodes and publishes it; BusError if LCM fails.
  template <typename T>
  void publish(const std::string& channel, const T& msg) {
    const std::string problem = problemWith(msg);
    if (!problem.empty()) throw InvalidMessage("publish on channel " + channel + ": " + problem);
    thread_local std::vector<uint8_t> buffer;
    const int size = msg.getEncodedSize();
    buffer.resize(static_cast<size_t>(size));
    if (msg.encode(buffer.data(), 0, size) != size)
      throw InvalidMessage("publish on channel " + channel + ": lcm encode failed");
    publishRaw(channel, buffer.data(), buffer.size());
  }

  /// Publishes bytes as they are, unchecked: for relaying tools and for tests that must put
  /// malformed data on a channel. Everything else uses publish().
  void publishBytes(const std::string& channel, const void* data, size_t size) {
    publishRaw(channel, data, size);
  }

  /// Calls `handler` (inside handle()) for every valid T received on `channel` (an exact
  /// name, not a pattern). The message reference is valid only during the call.
  template <typename T>
  SubscriptionId subscribe(const std::string& channel, Handler<T> handler) {
    return addSubscription(
        std::make_unique<detail::TypedSubscription<T>>(channel, std::move(handler)));
  }

  /// Keeps `latest` (which must outlive the subscription) updated with each valid T.
  template <typename T>
  SubscriptionId subscribeLatest(const std::string& channel, Latest<T>& latest) {
    return subscribe<T>(channel, [&latest](const T& m, const ReceiveInfo&) {
      latest.set(m, core::monotonicUtime());
    });
  }

  void unsubscribe(SubscriptionId id);
  /// How many received messages of a subscription may wait for handle() before LCM drops the
  /// oldest (LCM's default is 30): a recorder that must see every message raises it.
  /// Throws std::out_of_range for an unknown id, std::invalid_argument for capacity < 1.
  void setQueueCapacity(SubscriptionId id, int capacity);

  /// Waits up to `timeout_ms` for a message and dispatches what arrived. An exception thrown
  /// by a handler is rethrown from here. Throws BusError if LCM reports an error.
  HandleResult handle(int timeout_ms);

  /// Counts of a subscription (throws std::out_of_range for an unknown id).
  SubscriptionStats stats(SubscriptionId id) const;
  /// Messages dropped on all subscriptions so far.
  uint64_t droppedTotal() const;

 private:
  void publishRaw(const std::string& channel, const void* data, size_t size);
  SubscriptionId addSubscription(std::unique_ptr<detail::SubscriptionBase> sub);

  struct Lcm;
  std::unique_ptr<Lcm> lcm_;
  std::string url_;
  std::map<SubscriptionId, std::unique_ptr<detail::SubscriptionBase>> subscriptions_;
  SubscriptionId next_id_ = 1;
  std::exception_ptr handler_error_;
  bool end_of_input_ = false;
};

}  // namespace endoservo::messaging
