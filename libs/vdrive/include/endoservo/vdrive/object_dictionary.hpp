#pragma once
// The virtual drive's object dictionary: typed entries with access rights, PDO mappability,
// value ranges and per-entry validators, and the SDO server's view of it (every refused access
// answers with the CiA 301 abort code a real drive would send). The drive's own code reads and
// writes values directly (statusword, actual position), bypassing access rights.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace endoservo::vdrive {

enum class DataType : uint8_t { kUnsigned8, kInteger8, kUnsigned16, kInteger16, kUnsigned32, kInteger32 };
/// Size of the type in bytes (1, 2 or 4).
uint8_t sizeOf(DataType t);
bool isSigned(DataType t);

enum class Access : uint8_t {
  kReadOnly,   ///< the drive changes it, SDO may read (statusword, actual position)
  kConst,      ///< never changes (device type, identity)
  kReadWrite,
  kWriteOnly,
};

/// Result of a validator: 0 accepts the value, anything else is the SDO abort code to send.
using WriteValidator = std::function<uint32_t(uint32_t new_raw_value)>;

struct ObjectEntry {
  uint16_t index = 0;
  uint8_t subindex = 0;
  std::string name;                ///< for logs ("controlword")
  DataType type = DataType::kUnsigned32;
  Access access = Access::kReadWrite;
  bool pdo_mappable = false;
  uint32_t default_raw = 0;        ///< value after a reset, as raw little-endian bits
  int64_t min_value = INT64_MIN;   ///< writes outside [min, max] are aborted (0x06090031/32)
  int64_t max_value = INT64_MAX;
  uint32_t raw = 0;                ///< present value
  WriteValidator validator;        ///< extra checks (supported mode, mapping rules); may be empty

  /// The raw bits as the entry's type, sign-extended for signed types.
  int64_t asInteger() const;
};

/// An entry for ObjectDictionary::add(): what every entry names; no range, no validator.
ObjectEntry makeEntry(uint16_t index, uint8_t subindex, const char* name, DataType type, Access access,
                      uint32_t default_raw, bool pdo_mappable = false);

class ObjectDictionary {
 public:
  /// Adds an entry (its present value set to its default); throws VdriveError on a duplicate.
  void add(ObjectEntry entry);
  /// Sets the validator of an existing entry; throws VdriveError if the entry does not exist.
  void setValidator(uint16_t index, uint8_t subindex, WriteValidator validator);

  const ObjectEntry* find(uint16_t index, uint8_t subindex) const;
  bool hasIndex(uint16_t index) const;

  /// SDO upload: fills value and size, or returns the abort code (0 = success).
  uint32_t sdoRead(uint16_t index, uint8_t subindex, uint32_t& raw, uint8_t& size) const;
  /// SDO download of `size` bytes (0 = size not indicated: the entry's size is taken):
  /// checks existence, access, size, range and the validator; stores on success.
  /// Returns the abort code (0 = success).
  uint32_t sdoWrite(uint16_t index, uint8_t subindex, uint32_t raw, uint8_t size);

  /// The drive's own access (no rights checked); throw VdriveError on a missing entry.
  uint32_t raw(uint16_t index, uint8_t subindex = 0) const;
  int64_t integer(uint16_t index, uint8_t subindex = 0) const;
  void setRaw(uint16_t index, uint8_t subindex, uint32_t raw);

  /// Restores the defaults of every entry with first <= index <= last (CiA 301 reset node:
  /// 0x1000..0xFFFF; reset communication: 0x1000..0x1FFF).
  void resetToDefaults(uint16_t first_index, uint16_t last_index);

  std::vector<const ObjectEntry*> entries() const;

 private:
  static uint32_t key(uint16_t index, uint8_t subindex) {
    return (uint32_t{index} << 8) | subindex;
  }
  ObjectEntry& at(uint16_t index, uint8_t subindex);
  const ObjectEntry& at(uint16_t index, uint8_t subindex) const;
  std::map<uint32_t, ObjectEntry> entries_;
};

}  // namespace endoservo::vdrive
