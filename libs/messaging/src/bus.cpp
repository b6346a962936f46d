#include "endoservo/messaging/bus.hpp"

#include <stdexcept>

#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "endoservo/messaging/config.hpp"

namespace endoservo::messaging {

struct Bus::Lcm {
  explicit Lcm(const std::string& url) : lcm(url) {}
  lcm::LCM lcm;
};

namespace {

std::string resolveUrl(const std::string& url) {
  MessagingConfig c;
  c.lcm_url = url;
  return c.effectiveUrl();
}

// Called by LCM inside handle(), once per received message on a subscription's channel.
void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
               detail::SubscriptionBase* sub) {
  if (*sub->handler_error) return;  // a handler already failed in this handle(): stop
  const ReceiveInfo info{channel, rbuf->recv_utime, rbuf->data_size};
  std::string problem;
  try {
    problem = sub->dispatch(rbuf->data, rbuf->data_size, info);
  } catch (...) {
    // Never let an exception unwind through LCM's C code: handle() rethrows it.
    *sub->handler_error = std::current_exception();
    return;
  }
  if (problem.empty()) {
    ++sub->stats.received;
    return;
  }
  ++sub->stats.dropped;
  sub->stats.last_problem = problem;
  const uint64_t n = sub->drop_reports.countAndCheck(core::monotonicUtime());
  if (n > 0)
    spdlog::warn("LCM channel {}: dropped {} message(s) since the last report ({} in all): {}",
                 channel, n, sub->drop_reports.total(), problem);
}

}  // namespace

Bus::Bus(const std::string& url) : url_(resolveUrl(url)) {
  lcm_ = std::make_unique<Lcm>(url);
  if (!lcm_->lcm.good())
    throw BusError(url_,
                   "could not be opened (for udpm:// in a network namespace, the multicast "
                   "route is missing: ip link set lo up; ip route add 224.0.0.0/4 dev lo)");
}

Bus::~Bus() = default;

void Bus::publishRaw(const std::string& channel, const void* data, size_t size) {
  if (lcm_->lcm.publish(channel, data, static_cast<unsigned int>(size)) != 0)
    throw BusError(url_, "publish of " + std::to_string(size) + " bytes on channel " + channel +
                             " failed");
}

Bus::SubscriptionId Bus::addSubscription(std::unique_ptr<detail::SubscriptionBase> sub) {
  sub->handler_error = &handler_error_;
  sub->stats.channel = sub->channel;
  lcm::Subscription* s =
      lcm_->lcm.subscribeFunction<detail::SubscriptionBase*>(sub->channel, &onMessage, sub.get());
  if (s == nullptr) throw BusError(url_, "subscribe to channel " + sub->channel + " failed");
  sub->lcm_subscription = s;
  const SubscriptionId id = next_id_++;
  subscriptions_.emplace(id, std::move(sub));
  return id;
}

void Bus::unsubscribe(SubscriptionId id) {
  auto it = subscriptions_.find(id);
  if (it == subscriptions_.end()) return;
  lcm_->lcm.unsubscribe(static_cast<lcm::Subscription*>(it->second->lcm_subscription));
  subscriptions_.erase(it);
}

void Bus::setQueueCapacity(SubscriptionId id, int capacity) {
  if (capacity < 1) throw std::invalid_argument("queue capacity " + std::to_string(capacity) + " must be >= 1");
  static_cast<lcm::Subscription*>(subscriptions_.at(id)->lcm_subscription)->setQueueCapacity(capacity);
}

Bus::HandleResult Bus::handle(int timeout_ms) {
  if (end_of_input_) return HandleResult::kEndOfInput;
  errno = 0;
  const int rc = lcm_->lcm.handleTimeout(timeout_ms);
  const int err = errno;
  if (handler_error_) {
    std::exception_ptr e = handler_error_;
    handler_error_ = nullptr;
    std::rethrow_exception(e);
  }
  if (rc > 0) return HandleResult::kHandled;
  // A signal (SIGINT to stop the process) interrupts the wait: nothing was handled.
  if (rc == 0 || (rc < 0 && err == EINTR)) return HandleResult::kTimeout;
  if (url_.rfind("file://", 0) == 0) {  // the log provider returns an error at the end
    end_of_input_ = true;
    return HandleResult::kEndOfInput;
  }
  throw BusError(url_, std::string("handle() failed: ") + (err != 0 ? std::strerror(err) : "provider error"));
}

SubscriptionStats Bus::stats(SubscriptionId id) const { return subscriptions_.at(id)->stats; }

uint64_t Bus::droppedTotal() const {
  uint64_t n = 0;
  for (const auto& [id, sub] : subscriptions_) n += sub->stats.dropped;
  return n;
}

}  // namespace endoservo::messaging
