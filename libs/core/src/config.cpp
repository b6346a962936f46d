#include "endoservo/core/config.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace endoservo::core {

namespace {
std::string describe(const std::string& file, const std::string& key, int line,
                     const std::string& message) {
  std::ostringstream os;
  os << (file.empty() ? "<config>" : file);
  if (line > 0) os << ":" << line;
  if (!key.empty()) os << ": key '" << key << "'";
  os << ": " << message;
  return os.str();
}
}  // namespace

ConfigError::ConfigError(std::string file, std::string key, int line, const std::string& message)
    : Error(describe(file, key, line, message)),
      file_(std::move(file)),
      key_(std::move(key)),
      line_(line) {}

ConfigNode::ConfigNode(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

std::string ConfigNode::keyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int ConfigNode::line() const { return node_.Mark().line >= 0 ? node_.Mark().line + 1 : 0; }

void ConfigNode::fail(const std::string& key, const std::string& message) const {
  int line_no = 0;
  if (!key.empty() && node_.IsMap() && node_[key]) {
    line_no = node_[key].Mark().line + 1;
  } else {
    line_no = line();
  }
  throw ConfigError(file_, key.empty() ? path_ : keyPath(key), line_no, message);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && static_cast<bool>(node_[key]);
}

ConfigNode ConfigNode::child(const std::string& key) const {
  if (!node_.IsMap()) fail("", "expected a map");
  if (!has(key)) fail(key, "required key is missing");
  return ConfigNode(node_[key], file_, keyPath(key));
}

ConfigNode ConfigNode::section(const std::string& key) const {
  ConfigNode c = child(key);
  if (!c.node_.IsMap()) fail(key, "expected a map of settings");
  return c;
}

double ConfigNode::getInRange(const std::string& key, double lo, double hi) const {
  const double v = get<double>(key);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "value " << v << " is outside [" << lo << ", " << hi << "]";
    fail(key, os.str());
  }
  return v;
}

int ConfigNode::getIntInRange(const std::string& key, int lo, int hi) const {
  const int v = get<int>(key);
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << "value " << v << " is outside [" << lo << ", " << hi << "]";
    fail(key, os.str());
  }
  return v;
}

namespace {
/// A map key as text. YAML allows a sequence or a map as a key ("[a, b]: 1"); as<std::string>()
/// would throw YAML::TypedBadConversion past every handler that expects a ConfigError (found
/// by fuzzing).
std::string keyText(const YAML::Node& key, const std::string& file, const std::string& path) {
  if (!key.IsScalar())
    throw ConfigError(file, path.empty() ? "(key)" : path + ".(key)", key.Mark().line + 1,
                      "a key must be a plain name, not a list or a map");
  return key.Scalar();
}
}  // namespace

std::vector<std::string> ConfigNode::keys() const {
  std::vector<std::string> out;
  if (!node_.IsMap()) return out;
  for (const auto& kv : node_) out.push_back(keyText(kv.first, file_, path_));
  return out;
}

void ConfigNode::checkOnlyKeys(const std::vector<std::string>& allowed) const {
  if (!node_.IsMap()) fail("", "expected a map");
  for (const auto& kv : node_) {
    const std::string k = keyText(kv.first, file_, path_);
    bool ok = false;
    for (const auto& a : allowed) ok = ok || (a == k);
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ConfigError(file_, keyPath(k), kv.first.Mark().line + 1,
                        "unknown key (allowed here: " + list + ")");
    }
  }
}

void ConfigNode::checkOnlyKeys(std::initializer_list<const char*> allowed) const {
  std::vector<std::string> v;
  for (const char* a : allowed) v.emplace_back(a);
  checkOnlyKeys(v);
}

ConfigDocument ConfigDocument::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", 0, "cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

ConfigDocument ConfigDocument::parse(const std::string& text, const std::string& name) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ConfigError(name, "", 1, "top level must be a map of sections");
    return ConfigDocument(root, name);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(name, "", e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
}

void ConfigDocument::applyOverride(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(file_, assignment, 0, "override must look like section.key=value");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ks(key);
  for (std::string p; std::getline(ks, p, '.');) {
    if (p.empty()) throw ConfigError(file_, key, 0, "empty component in override key");
    parts.push_back(p);
  }
  // yaml-cpp's operator[] on non-const nodes creates entries; walk with explicit checks so that
  // an unknown key is reported, then assign through a chain of references.
  std::vector<YAML::Node> chain{root_};
  for (size_t i = 0; i < parts.size(); ++i) {
    const YAML::Node& cur = chain.back();
    if (!cur.IsMap() || !cur[parts[i]])
      throw ConfigError(file_, key, 0, "override names a key that is not in the config");
    chain.push_back(cur[parts[i]]);
  }
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file_, key, 0, "override value '" + value + "' is not valid YAML");
  }
  if (!chain.back().IsScalar() || !parsed.IsScalar())
    throw ConfigError(file_, key, 0, "only scalar settings can be overridden");
  chain.back() = parsed;
}

void applyOverrides(const std::vector<ConfigDocument*>& docs,
                    const std::vector<std::string>& assignments) {
  for (const std::string& assignment : assignments) {
    const std::string section = assignment.substr(0, std::min(assignment.find('.'), assignment.find('=')));
    ConfigDocument* target = nullptr;
    std::string files;
    for (ConfigDocument* d : docs) {
      files += (files.empty() ? "" : ", ") + d->file();
      if (!target && !section.empty() && d->root().has(section)) target = d;
    }
    if (!target)
      throw ConfigError(files, assignment, 0, "override names a section '" + section +
                                                  "' that none of these config files has");
    target->applyOverride(assignment);
  }
}

std::string defaultConfigDir() {
  if (const char* env = std::getenv("ENDOSERVO_CONFIG_DIR"); env && *env) return env;
  return ENDOSERVO_DEFAULT_CONFIG_DIR;
}

std::string defaultConfigPath(const std::string& name) { return defaultConfigDir() + "/" + name; }

}  // namespace endoservo::core
