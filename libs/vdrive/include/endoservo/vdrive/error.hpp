#pragma once
// The virtual drive library's one exception root.
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::vdrive {

/// Root of the virtual drive's errors: a bad drive configuration (node id out of range, a
/// negative acceleration) or a misuse of the simulator. Protocol problems on the bus are
/// never thrown: the drive answers them the way a real drive does (SDO abort, ignore, EMCY).
class VdriveError : public core::Error {
 public:
  using core::Error::Error;
};

}  // namespace endoservo::vdrive
