#pragma once
// Conversion between the project's Frame/Filter and the kernel's struct can_frame/can_filter.
// Pure functions, tested without a socket; SocketCanBus is their only production user.
#include <linux/can.h>

#include <cstdint>
#include <string>

#include "endoservo/can/filter.hpp"
#include "endoservo/can/frame.hpp"

namespace endoservo::can {

/// The kernel's can_id: identifier plus CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG.
canid_t kernelId(const Frame& frame);

/// Throws FrameFormatError (naming `interface_name`) for a frame validate() rejects.
struct can_frame toKernelFrame(const Frame& frame, const std::string& interface_name = "");

/// Never throws: a length above 8 (which a classic CAN_RAW socket does not deliver) is clamped
/// to 8, and the identifier is masked to the width its flags say.
Frame fromKernelFrame(const struct can_frame& kernel_frame, int64_t timestamp_utime = 0);

/// The kernel filter that behaves as Filter documents (format bit in the mask, CAN_INV_FILTER).
struct can_filter toKernelFilter(const Filter& filter);

}  // namespace endoservo::can
