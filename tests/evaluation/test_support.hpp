#pragma once
// Helpers shared by the evaluation tests.
//
// TempFolder: a fresh folder under the system's temporary directory, removed with everything in it when the
// test ends, so tests never see each other's files.
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace endoservo::evaluation::testing {

/// Runs `f`, expects it to throw E, and returns E's what() (empty, with a test failure, if not).
template <typename E, typename F>
std::string messageOf(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return {};
}

class TempFolder {
 public:
  explicit TempFolder(const std::string& tag = "eval") {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("endoservo-" + tag + "-" + std::to_string(::getpid()) + "-" +
             std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

  /// Writes `text` into `name` (folders created as needed) and returns its path.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const auto file = path_ / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace endoservo::evaluation::testing
