#pragma once
// Hand-offs between the terminal's threads that never make the control thread wait: a
// latest-value slot (a triple buffer) for data where only the newest counts (frames, master
// commands, force readings, the live view's snapshot), a bounded single-producer
// single-consumer queue for data where every item counts (targets, tracker inits, outgoing
// messages), and a wake-up the control thread sleeps on until a frame arrives or its deadline.
//
// Both containers hold their items in slots made at construction; an item is copy-assigned
// into a slot, so a slot's strings and buffers keep their capacity and a steady flow of items
// of one size allocates nothing.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <semaphore.h>

namespace endoservo::control {

/// The latest value from one writer thread to one reader thread, wait-free on both sides: three
/// slots, one being written, one being read, and one holding the newest published value.
template <typename T>
class LatestSlot {
 public:
  /// Writer: the slot to fill; it holds an older value whose storage the new one may reuse.
  T& writeSlot() { return slots_[write_]; }
  /// Writer: makes the filled slot the newest value.
  void publish() { write_ = state_.exchange(write_ | kFresh, std::memory_order_acq_rel) & kIndex; }
  /// Reader: takes the newest value if one was published since the last take (true), which
  /// readSlot() then holds until the next take.
  bool take() {
    if ((state_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    read_ = state_.exchange(read_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  /// Reader: the value last taken (default-constructed before the first).
  T& readSlot() { return slots_[read_]; }
  const T& readSlot() const { return slots_[read_]; }

 private:
  static constexpr int kIndex = 3;  ///< the low bits: which slot is the middle one
  static constexpr int kFresh = 4;  ///< the middle slot holds a value not yet taken
  std::array<T, 3> slots_{};
  int write_ = 0;
  int read_ = 1;
  std::atomic<int> state_{2};
};

/// A bounded queue from one producer thread to one consumer thread, lock-free: a full queue
/// refuses the item (the producer counts it) instead of blocking.
template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : slots_(capacity + 1) {}
  /// Producer: copies `item` in; false (nothing changed) when the queue is full.
  bool push(const T& item) {
    return pushWith([&item](T& slot) { slot = item; });
  }
  /// Producer: `fill(slot)` writes the item into its slot in place; false (fill not called)
  /// when the queue is full.
  template <typename Fill>
  bool pushWith(Fill&& fill) {
    const size_t head = head_.load(std::memory_order_relaxed);
    const size_t next = (head + 1) % slots_.size();
    if (next == tail_.load(std::memory_order_acquire)) return false;
    fill(slots_[head]);
    head_.store(next, std::memory_order_release);
    return true;
  }
  /// Consumer: the oldest item, or nullptr when empty; valid until pop().
  T* front() {
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[tail];
  }
  /// Consumer: drops the item front() returned.
  void pop() { tail_.store((tail_.load(std::memory_order_relaxed) + 1) % slots_.size(), std::memory_order_release); }
  size_t capacity() const { return slots_.size() - 1; }

 private:
  std::vector<T> slots_;
  std::atomic<size_t> head_{0};  ///< the next slot the producer fills
  std::atomic<size_t> tail_{0};  ///< the oldest slot not yet consumed
};

/// Wakes one waiting thread (a POSIX semaphore: post() is lock-free and never blocks, so a
/// normal-priority thread may wake the SCHED_FIFO one without sharing a lock with it).
class Wakeup {
 public:
  Wakeup();
  ~Wakeup();
  Wakeup(const Wakeup&) = delete;
  Wakeup& operator=(const Wakeup&) = delete;
  void post();
  /// Waits until post() or the monotonic time `deadline_utime`; true if posted (every post
  /// since the last wait is consumed at once).
  bool waitUntil(int64_t deadline_utime);

 private:
  sem_t sem_;
};

}  // namespace endoservo::control
