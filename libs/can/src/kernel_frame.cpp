#include "endoservo/can/kernel_frame.hpp"

#include <cstring>

namespace endoservo::can {

canid_t kernelId(const Frame& frame) {
  if (frame.error) return CAN_ERR_FLAG | (frame.id & CAN_ERR_MASK);
  canid_t id = frame.extended ? (frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG : frame.id & CAN_SFF_MASK;
  if (frame.remote) id |= CAN_RTR_FLAG;
  return id;
}

struct can_frame toKernelFrame(const Frame& frame, const std::string& interface_name) {
  validate(frame, interface_name);
  struct can_frame k;
  std::memset(&k, 0, sizeof k);
  k.can_id = kernelId(frame);
  k.len = frame.dlc;
  if (!frame.remote) std::memcpy(k.data, frame.data.data(), frame.dlc);
  return k;
}

Frame fromKernelFrame(const struct can_frame& kernel_frame, int64_t timestamp_utime) {
  Frame f;
  const canid_t id = kernel_frame.can_id;
  f.error = (id & CAN_ERR_FLAG) != 0;
  if (f.error) {
    f.id = id & CAN_ERR_MASK;
  } else {
    f.extended = (id & CAN_EFF_FLAG) != 0;
    f.remote = (id & CAN_RTR_FLAG) != 0;
    f.id = f.extended ? id & CAN_EFF_MASK : id & CAN_SFF_MASK;
  }
  f.dlc = kernel_frame.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : kernel_frame.len;
  // A remote frame's length is a request, its data bytes mean nothing: keep them zero.
  if (!f.remote) std::memcpy(f.data.data(), kernel_frame.data, f.dlc);
  f.timestamp_utime = timestamp_utime;
  return f;
}

struct can_filter toKernelFilter(const Filter& filter) {
  struct can_filter k;
  if (filter.extended) {
    k.can_id = (filter.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    k.can_mask = (filter.mask & CAN_EFF_MASK) | CAN_EFF_FLAG;
  } else {
    k.can_id = filter.id & CAN_SFF_MASK;
    k.can_mask = (filter.mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
  }
  if (filter.inverted) k.can_id |= CAN_INV_FILTER;
  return k;
}

}  // namespace endoservo::can
