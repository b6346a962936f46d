#include "endoservo/harness/virtual_slave.hpp"

namespace endoservo::harness {

VirtualSlave::VirtualSlave(const axes::AxesConfig& cfg) : clock_(core::steadyClock()) {
  master_end_ = bus_.connect("terminal");
  drives_ = std::make_unique<SimulatedSlave>(SimulatedSlave::inProcess(bus_), cfg,
                                             SimulatedSlave::Timing::kRealTime);
  axes_ = std::make_unique<axes::CanopenSlaveAxes>(*master_end_, cfg, clock_);
}

VirtualSlave::VirtualSlave(const axes::AxesConfig& cfg, core::SimulatedClock& clock)
    : clock_(clock), simulated_(&clock) {
  master_end_ = bus_.connect("terminal");
  simulated_bus_ = std::make_unique<SimulatedTimeBus>(*master_end_, clock);
  drives_ = std::make_unique<SimulatedSlave>(SimulatedSlave::inProcess(bus_), cfg,
                                             SimulatedSlave::Timing::kStepped);
  listener_ = clock.addListener([this](int64_t now) { drives_->poll(now); });
  axes_ = std::make_unique<axes::CanopenSlaveAxes>(*simulated_bus_, cfg, clock_);
}

VirtualSlave::~VirtualSlave() {
  axes_.reset();
  if (simulated_) simulated_->removeListener(listener_);
  drives_->stop();
}

}  // namespace endoservo::harness
