#include "tags.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <gdcmByteValue.h>
#include <gdcmDataElement.h>

#include "endoservo/dicom/error.hpp"

namespace endoservo::dicom::tags {

std::string Named::text() const {
  char where[16];
  std::snprintf(where, sizeof where, "(%04X,%04X)", group, element);
  return std::string(keyword) + " " + where;
}

namespace {

// The value bytes of an element, or nullptr when absent, empty or not a plain value (a
// sequence or fragments).
const gdcm::ByteValue* bytesOf(const gdcm::DataSet& data_set, const Named& tag) {
  if (!data_set.FindDataElement(tag.tag())) return nullptr;
  const gdcm::DataElement& element = data_set.GetDataElement(tag.tag());
  const gdcm::ByteValue* bytes = element.GetByteValue();
  if (bytes == nullptr || bytes->GetLength() == 0 || bytes->GetPointer() == nullptr) return nullptr;
  return bytes;
}

std::string trimmed(std::string s) {
  const char* const padding = " \t\r\n";
  while (!s.empty() && (s.back() == '\0' || std::strchr(padding, s.back()) != nullptr)) s.pop_back();
  size_t start = 0;
  while (start < s.size() && std::strchr(padding, s[start]) != nullptr) ++start;
  return s.substr(start);
}

}  // namespace

std::optional<std::string> TagReader::text(const Named& tag) const {
  const gdcm::ByteValue* bytes = bytesOf(data_set_, tag);
  if (bytes == nullptr) return std::nullopt;
  std::string value = trimmed(std::string(bytes->GetPointer(), bytes->GetLength()));
  if (value.empty()) return std::nullopt;
  return value;
}

std::optional<uint16_t> TagReader::unsignedShort(const Named& tag) const {
  const gdcm::ByteValue* bytes = bytesOf(data_set_, tag);
  if (bytes == nullptr) return std::nullopt;
  if (bytes->GetLength() != 2) {
    invalid(tag, "is " + std::to_string(bytes->GetLength()) + " bytes long, expected 2 (US)");
  }
  const auto* p = reinterpret_cast<const unsigned char*>(bytes->GetPointer());
  return static_cast<uint16_t>(p[0] | (p[1] << 8));  // little endian
}

uint16_t TagReader::requiredUnsignedShort(const Named& tag) const {
  const auto value = unsignedShort(tag);
  if (!value) missing(tag, "needed to read the pixels");
  return *value;
}

std::vector<double> TagReader::numbers(const Named& tag) const {
  const auto value = text(tag);
  std::vector<double> out;
  if (!value) return out;
  size_t start = 0;
  while (start <= value->size()) {
    const size_t end = std::min(value->find('\\', start), value->size());
    const std::string item = trimmed(value->substr(start, end - start));
    char* stop = nullptr;
    const double x = std::strtod(item.c_str(), &stop);
    if (item.empty() || stop == nullptr || *stop != '\0' || !std::isfinite(x)) {
      invalid(tag, "holds '" + *value + "', which is not a list of numbers");
    }
    out.push_back(x);
    start = end + 1;
  }
  return out;
}

std::optional<double> TagReader::number(const Named& tag) const {
  const auto values = numbers(tag);
  if (values.empty()) return std::nullopt;
  return values.front();
}

void TagReader::missing(const Named& tag, const std::string& why) const {
  throw MissingTag(file_, "no " + tag.text() + ": " + why);
}

void TagReader::invalid(const Named& tag, const std::string& what) const {
  throw InvalidTag(file_, tag.text() + " " + what);
}

}  // namespace endoservo::dicom::tags
