#include "candump_log.hpp"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "endoservo/can/error.hpp"

namespace endoservo::realbus {

std::vector<LoggedFrame> readCandumpLog(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read candump log " + path);
  std::string content((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  // candump may be writing: a last line without its newline is not complete yet.
  content.resize(content.rfind('\n') == std::string::npos ? 0 : content.rfind('\n') + 1);
  std::istringstream in(content);
  std::vector<LoggedFrame> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::string stamp, iface, text;
    fields >> stamp >> iface >> text;
    long long sec = 0, usec = 0;
    if (text.empty() || std::sscanf(stamp.c_str(), "(%lld.%lld)", &sec, &usec) != 2)
      throw std::runtime_error(path + ":" + std::to_string(number) +
                               ": not a candump -L line: '" + line + "'");
    LoggedFrame f;
    f.wall_utime = sec * 1'000'000 + usec;
    f.interface_name = iface;
    try {
      f.frame = can::parseFrame(text);
    } catch (const can::Error& e) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + e.what());
    }
    out.push_back(f);
  }
  return out;
}

std::vector<LoggedFrame> withId(const std::vector<LoggedFrame>& log, uint32_t id) {
  std::vector<LoggedFrame> out;
  for (const auto& f : log)
    if (!f.frame.error && !f.frame.extended && f.frame.id == id) out.push_back(f);
  return out;
}

double meanGapUs(const std::vector<LoggedFrame>& frames) {
  if (frames.size() < 2) return 0.0;
  return static_cast<double>(frames.back().wall_utime - frames.front().wall_utime) /
         static_cast<double>(frames.size() - 1);
}

uint16_t u16At(const can::Frame& f, int offset) {
  return static_cast<uint16_t>(f.data[offset] | (f.data[offset + 1] << 8));
}

int32_t i32At(const can::Frame& f, int offset) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t{f.data[offset + i]} << (8 * i);
  return static_cast<int32_t>(v);
}

}  // namespace endoservo::realbus
