#pragma once
// Reading YAML config files so that a typo or a bad value is an error naming the file, the key
// and the line, never a silent default.
//
// Usage:
//   auto doc = endoservo::core::ConfigDocument::load("config/tracker.yaml");
//   doc.applyOverride("tracker.epsilon=0.2");          // from the command line
//   auto t = doc.section("tracker");                  // throws if missing
//   double eps = t.get<double>("epsilon");            // throws if missing or not a number
//   t.checkOnlyKeys({"epsilon", "max_iter", ...});    // throws on an unknown key (typo)
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "endoservo/core/error.hpp"

namespace endoservo::core {

/// Root of this library's errors. what() names the file, the key path and the line.
class ConfigError : public core::Error {
 public:
  ConfigError(std::string file, std::string key, int line, const std::string& message);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  int line() const { return line_; }  ///< 1-based; 0 when unknown (key missing)

 private:
  std::string file_;
  std::string key_;
  int line_;
};

/// A node of a config document, remembering which file and key path it came from.
class ConfigNode {
 public:
  ConfigNode(YAML::Node node, std::string file, std::string path);

  bool has(const std::string& key) const;
  /// The child map `key`; throws ConfigError if missing or not a map.
  ConfigNode section(const std::string& key) const;
  /// The child `key` of any kind; throws if missing.
  ConfigNode child(const std::string& key) const;

  /// The value at `key` converted to T; throws ConfigError if missing or not convertible.
  template <typename T>
  T get(const std::string& key) const;
  /// The value at `key`, or `fallback` when the key is absent (a present but bad value throws).
  /// Use only where the documented meaning of "absent" is `fallback`.
  template <typename T>
  T getOr(const std::string& key, const T& fallback) const;
  /// get<double>() that also checks lo <= value <= hi.
  double getInRange(const std::string& key, double lo, double hi) const;
  /// get<int>() that also checks lo <= value <= hi.
  int getIntInRange(const std::string& key, int lo, int hi) const;

  /// Throws ConfigError naming the first key of this map that is not in `allowed`.
  void checkOnlyKeys(std::initializer_list<const char*> allowed) const;
  void checkOnlyKeys(const std::vector<std::string>& allowed) const;

  std::vector<std::string> keys() const;
  const YAML::Node& yaml() const { return node_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  int line() const;  ///< 1-based line of this node in the file, 0 if unknown

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  std::string keyPath(const std::string& key) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

/// A whole config file.
class ConfigDocument {
 public:
  /// Parses `path`; throws ConfigError on a missing file or a YAML syntax error (with line).
  static ConfigDocument load(const std::string& path);
  /// Parses YAML text (for tests and embedded defaults); `name` is used in messages.
  static ConfigDocument parse(const std::string& text, const std::string& name);

  /// Applies "a.b.c=value" (value parsed as YAML scalar). The key must already exist in the
  /// document, so a misspelt override is an error rather than an ignored setting.
  void applyOverride(const std::string& assignment);

  // yaml-cpp nodes are shared references: copies clone the tree so that an override applied to
  // one copy never shows up in another.
  ConfigDocument(const ConfigDocument& other) : root_(YAML::Clone(other.root_)), file_(other.file_) {}
  ConfigDocument& operator=(const ConfigDocument& other) {
    if (this != &other) {
      root_ = YAML::Clone(other.root_);
      file_ = other.file_;
    }
    return *this;
  }
  ConfigDocument(ConfigDocument&&) = default;
  ConfigDocument& operator=(ConfigDocument&&) = default;

  ConfigNode root() const { return ConfigNode(root_, file_, ""); }
  ConfigNode section(const std::string& key) const { return root().section(key); }
  const std::string& file() const { return file_; }

 private:
  ConfigDocument(YAML::Node root, std::string file) : root_(std::move(root)), file_(std::move(file)) {}
  YAML::Node root_;
  std::string file_;
};

/// The one --set mechanism of every app: each "section.key=value" goes to the first of `docs`
/// whose top level has `section` (apps load one document per config file). Throws ConfigError
/// naming the assignment and the files searched when none has it, and whatever
/// ConfigDocument::applyOverride throws (unknown key, bad value).
void applyOverrides(const std::vector<ConfigDocument*>& docs,
                    const std::vector<std::string>& assignments);

/// The folder of the project's default config files (the source tree's config/ at build time,
/// overridable with the ENDOSERVO_CONFIG_DIR environment variable).
std::string defaultConfigDir();
/// defaultConfigDir() + "/" + name.
std::string defaultConfigPath(const std::string& name);

// ---- template definitions ----
template <typename T>
T ConfigNode::get(const std::string& key) const {
  if (!has(key)) fail(key, "required key is missing");
  YAML::Node value = node_[key];
  try {
    return value.as<T>();
  } catch (const YAML::Exception&) {
    ConfigError err(file_, keyPath(key), value.Mark().line + 1,
                    "value '" + (value.IsScalar() ? value.Scalar() : std::string("<non-scalar>")) +
                        "' has the wrong type");
    throw err;
  }
}

template <typename T>
T ConfigNode::getOr(const std::string& key, const T& fallback) const {
  if (!has(key)) return fallback;
  return get<T>(key);
}

}  // namespace endoservo::core
