#include "endoservo/vdrive/object_dictionary.hpp"

#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {

namespace abort_code = canopen::sdo_abort;
using canopen::objectName;

uint8_t sizeOf(DataType t) {
  switch (t) {
    case DataType::kUnsigned8:
    case DataType::kInteger8: return 1;
    case DataType::kUnsigned16:
    case DataType::kInteger16: return 2;
    case DataType::kUnsigned32:
    case DataType::kInteger32: return 4;
  }
  return 4;
}

bool isSigned(DataType t) {
  return t == DataType::kInteger8 || t == DataType::kInteger16 || t == DataType::kInteger32;
}

namespace {
uint32_t maskFor(DataType t) {
  const uint8_t n = sizeOf(t);
  return n == 4 ? 0xFFFFFFFFu : ((1u << (8 * n)) - 1u);
}

int64_t interpret(DataType t, uint32_t raw) {
  switch (t) {
    case DataType::kUnsigned8: return raw & 0xFFu;
    case DataType::kInteger8: return static_cast<int8_t>(raw & 0xFFu);
    case DataType::kUnsigned16: return raw & 0xFFFFu;
    case DataType::kInteger16: return static_cast<int16_t>(raw & 0xFFFFu);
    case DataType::kUnsigned32: return raw;
    case DataType::kInteger32: return static_cast<int32_t>(raw);
  }
  return raw;
}
}  // namespace

int64_t ObjectEntry::asInteger() const { return interpret(type, raw); }

ObjectEntry makeEntry(uint16_t index, uint8_t subindex, const char* name, DataType type, Access access,
                      uint32_t default_raw, bool pdo_mappable) {
  ObjectEntry e;
  e.index = index;
  e.subindex = subindex;
  e.name = name;
  e.type = type;
  e.access = access;
  e.default_raw = default_raw;
  e.pdo_mappable = pdo_mappable;
  return e;
}

void ObjectDictionary::add(ObjectEntry entry) {
  entry.default_raw &= maskFor(entry.type);
  entry.raw = entry.default_raw;
  const uint32_t k = key(entry.index, entry.subindex);
  if (entries_.count(k))
    throw VdriveError("object dictionary: " + objectName(entry.index, entry.subindex) +
                      " added twice");
  entries_.emplace(k, std::move(entry));
}

void ObjectDictionary::setValidator(uint16_t index, uint8_t subindex, WriteValidator v) {
  at(index, subindex).validator = std::move(v);
}

const ObjectEntry* ObjectDictionary::find(uint16_t index, uint8_t subindex) const {
  auto it = entries_.find(key(index, subindex));
  return it == entries_.end() ? nullptr : &it->second;
}

bool ObjectDictionary::hasIndex(uint16_t index) const {
  auto it = entries_.lower_bound(key(index, 0));
  return it != entries_.end() && it->second.index == index;
}

uint32_t ObjectDictionary::sdoRead(uint16_t index, uint8_t subindex, uint32_t& raw,
                                   uint8_t& size) const {
  const ObjectEntry* e = find(index, subindex);
  if (!e) return hasIndex(index) ? abort_code::kNoSuchSubindex : abort_code::kNoSuchObject;
  if (e->access == Access::kWriteOnly) return abort_code::kWriteOnly;
  raw = e->raw;
  size = sizeOf(e->type);
  return 0;
}

uint32_t ObjectDictionary::sdoWrite(uint16_t index, uint8_t subindex, uint32_t raw,
                                    uint8_t size) {
  auto it = entries_.find(key(index, subindex));
  if (it == entries_.end())
    return hasIndex(index) ? abort_code::kNoSuchSubindex : abort_code::kNoSuchObject;
  ObjectEntry& e = it->second;
  if (e.access == Access::kReadOnly || e.access == Access::kConst) return abort_code::kReadOnly;
  const uint8_t entry_size = sizeOf(e.type);
  if (size != 0 && size != entry_size)
    return size > entry_size ? abort_code::kLengthTooHigh : abort_code::kLengthTooLow;
  raw &= maskFor(e.type);
  const int64_t value = interpret(e.type, raw);
  if (value > e.max_value) return abort_code::kValueTooHigh;
  if (value < e.min_value) return abort_code::kValueTooLow;
  if (e.validator) {
    if (const uint32_t refused = e.validator(raw)) return refused;
  }
  e.raw = raw;
  return 0;
}

ObjectEntry& ObjectDictionary::at(uint16_t index, uint8_t subindex) {
  auto it = entries_.find(key(index, subindex));
  if (it == entries_.end())
    throw VdriveError("object dictionary: no entry " + objectName(index, subindex));
  return it->second;
}

const ObjectEntry& ObjectDictionary::at(uint16_t index, uint8_t subindex) const {
  auto it = entries_.find(key(index, subindex));
  if (it == entries_.end())
    throw VdriveError("object dictionary: no entry " + objectName(index, subindex));
  return it->second;
}

uint32_t ObjectDictionary::raw(uint16_t index, uint8_t subindex) const {
  return at(index, subindex).raw;
}

int64_t ObjectDictionary::integer(uint16_t index, uint8_t subindex) const {
  return at(index, subindex).asInteger();
}

void ObjectDictionary::setRaw(uint16_t index, uint8_t subindex, uint32_t raw) {
  ObjectEntry& e = at(index, subindex);
  e.raw = raw & maskFor(e.type);
}

void ObjectDictionary::resetToDefaults(uint16_t first_index, uint16_t last_index) {
  for (auto& [k, e] : entries_) {
    (void)k;
    if (e.index >= first_index && e.index <= last_index) e.raw = e.default_raw;
  }
}

std::vector<const ObjectEntry*> ObjectDictionary::entries() const {
  std::vector<const ObjectEntry*> out;
  out.reserve(entries_.size());
  for (const auto& [k, e] : entries_) {
    (void)k;
    out.push_back(&e);
  }
  return out;
}

}  // namespace endoservo::vdrive
