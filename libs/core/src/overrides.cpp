#include "endoservo/core/overrides.hpp"

namespace endoservo::core {

void applyOverrides(std::initializer_list<ConfigDocument*> docs, const std::vector<std::string>& assignments) {
  for (const std::string& a : assignments) {
    const std::string section = a.substr(0, a.find('.'));
    ConfigDocument* target = nullptr;
    for (ConfigDocument* d : docs)
      if (!target && d->root().has(section)) target = d;
    if (!target) throw ConfigError("", a, 0, "override names a section that no config file of this app has");
    target->applyOverride(a);
  }
}

}  // namespace endoservo::core
