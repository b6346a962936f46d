#pragma once
// --set section.key=value for an app that reads several config files: the override goes to the
// one document that has that section; none having it is an error naming the assignment.
#include <initializer_list>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"

namespace endoservo::core {

/// Applies each "section.key=value" to the first of `docs` with that section; throws
/// ConfigError when none has it (or when the key does not exist there).
void applyOverrides(std::initializer_list<ConfigDocument*> docs, const std::vector<std::string>& assignments);

}  // namespace endoservo::core
