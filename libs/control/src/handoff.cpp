#include "endoservo/control/handoff.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>

namespace endoservo::control {

Wakeup::Wakeup() {
  if (sem_init(&sem_, 0, 0) != 0)
    throw std::runtime_error(std::string("Wakeup: sem_init failed: ") + std::strerror(errno));
}

Wakeup::~Wakeup() { sem_destroy(&sem_); }

void Wakeup::post() { sem_post(&sem_); }

bool Wakeup::waitUntil(int64_t deadline_utime) {
  timespec ts{};
  ts.tv_sec = deadline_utime / 1'000'000;
  ts.tv_nsec = (deadline_utime % 1'000'000) * 1000;
  int rc;
  do {
    rc = sem_clockwait(&sem_, CLOCK_MONOTONIC, &ts);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) return false;  // ETIMEDOUT
  while (sem_trywait(&sem_) == 0) {
  }
  return true;
}

}  // namespace endoservo::control
