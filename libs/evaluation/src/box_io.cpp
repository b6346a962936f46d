#include "endoservo/evaluation/box_io.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "endoservo/evaluation/errors.hpp"

namespace endoservo::evaluation {

namespace {

constexpr int kBoxFields = 4;

// A line as the user sees it in messages (without its line break, shortened if very long).
std::string quoted(const std::string& text) {
  constexpr size_t kMaxShown = 60;
  std::string shown = text.size() > kMaxShown ? text.substr(0, kMaxShown) + "..." : text;
  return "'" + shown + "'";
}

bool isBlank(const std::string& text) {
  for (char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

// Origin offset: subtracting it from a file's x, y gives the tracker's 0-based corner.
double originOffset(BoxOrigin origin) { return origin == BoxOrigin::kOneBased ? 1.0 : 0.0; }

}  // namespace

tracking::Box parseBoxLine(const std::string& text, BoxOrigin origin, const std::string& file,
                           int line) {
  double values[kBoxFields];
  const char* p = text.c_str();
  const char* const end = p + text.size();
  auto skipSpace = [&] {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
  };
  for (int i = 0; i < kBoxFields; ++i) {
    skipSpace();
    // Between two numbers: spaces, at most one comma, spaces.
    if (i > 0 && p < end && *p == ',') {
      ++p;
      skipSpace();
    }
    if (p >= end) {
      throw MalformedBox(file, line,
                         "expected 4 numbers x,y,w,h, found " + std::to_string(i) + " in " +
                             quoted(text));
    }
    errno = 0;
    char* after = nullptr;
    const double v = std::strtod(p, &after);
    if (after == p) {
      throw MalformedBox(file, line,
                         "field " + std::to_string(i + 1) + " is not a number in " + quoted(text));
    }
    if (errno == ERANGE || !std::isfinite(v)) {
      throw MalformedBox(file, line,
                         "field " + std::to_string(i + 1) + " is not a finite number in " +
                             quoted(text));
    }
    values[i] = v;
    p = after;
  }
  skipSpace();
  if (p < end && *p == ',') {
    ++p;
    skipSpace();
  }
  if (p < end) {
    throw MalformedBox(file, line, "unexpected text after 4 numbers x,y,w,h in " + quoted(text));
  }
  const double w = values[2];
  const double h = values[3];
  if (!(w > 0.0) || !(h > 0.0)) {
    std::ostringstream msg;
    msg << "box has zero or negative size (w=" << w << ", h=" << h << ") in " << quoted(text);
    throw InvalidBox(file, line, msg.str());
  }
  const double offset = originOffset(origin);
  return tracking::Box::fromCorner(values[0] - offset, values[1] - offset, w, h);
}

std::vector<tracking::Box> readBoxFile(const std::string& path, BoxOrigin origin) {
  std::ifstream in(path);
  if (!in) {
    throw MissingInput(path, 0, std::string("cannot open box file: ") + std::strerror(errno));
  }
  std::vector<tracking::Box> boxes;
  std::string text;
  int line = 0;
  int first_blank_line = 0;  // a blank line is only fine if nothing follows it
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();  // files written on Windows
    if (isBlank(text)) {
      if (first_blank_line == 0) first_blank_line = line;
      continue;
    }
    if (first_blank_line != 0) {
      throw MalformedBox(path, first_blank_line,
                         "blank line before more boxes (every line must be one frame's box)");
    }
    boxes.push_back(parseBoxLine(text, origin, path, line));
  }
  if (boxes.empty()) throw MalformedBox(path, 0, "file holds no box");
  return boxes;
}

std::string formatBoxLine(const tracking::Box& box, BoxOrigin origin) {
  const double offset = originOffset(origin);
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.2f,%.2f,%.2f,%.2f", box.left() + offset, box.top() + offset,
                box.width, box.height);
  return buf;
}

void writeBoxFile(const std::string& path, const std::vector<tracking::Box>& boxes,
                  BoxOrigin origin) {
  std::ofstream out(path);
  if (!out) throw WriteError(path, 0, std::string("cannot create file: ") + std::strerror(errno));
  for (const auto& box : boxes) out << formatBoxLine(box, origin) << '\n';
  out.flush();
  if (!out) throw WriteError(path, 0, "write failed");
}

namespace {
std::string describe(const tracking::Box& box, int width, int height) {
  std::ostringstream msg;
  msg << "box (0-based corner x=" << box.left() << ", y=" << box.top() << ", w=" << box.width
      << ", h=" << box.height << ")";
  msg << " for a " << width << "x" << height << " image";
  return msg.str();
}
}  // namespace

void checkBoxInsideImage(const tracking::Box& box, int width, int height,
                         const std::string& file, int line) {
  const double slack = kInsideImageSlackPx;
  const bool inside = box.left() >= -slack && box.top() >= -slack &&
                      box.left() + box.width <= width + slack &&
                      box.top() + box.height <= height + slack;
  if (!inside) {
    throw InvalidBox(file, line, describe(box, width, height) + " is not inside the image");
  }
}

void checkBoxOverlapsImage(const tracking::Box& box, int width, int height,
                           const std::string& file, int line) {
  const bool overlaps = box.left() < width && box.top() < height &&
                        box.left() + box.width > 0.0 && box.top() + box.height > 0.0;
  if (!overlaps) {
    throw InvalidBox(file, line, describe(box, width, height) + " lies outside the image");
  }
}

}  // namespace endoservo::evaluation
