# core: what every library shares: reading config files with errors that name the file, key
# and line; clocks in microseconds (the steady clock and a simulated one, injected into what
# runs in either time); real-time scheduling; log set-up and rate-limited logging.
add_library(endoservo_core
  src/config.cpp
  src/length_config.cpp
  src/clock.cpp
  src/realtime.cpp
  src/log.cpp)
add_library(endoservo::core ALIAS endoservo_core)
target_include_directories(endoservo_core PUBLIC include)
target_link_libraries(endoservo_core
  PUBLIC yaml-cpp spdlog::spdlog
  PRIVATE endoservo::warnings)
target_compile_definitions(endoservo_core PUBLIC
  ENDOSERVO_DEFAULT_CONFIG_DIR="${ENDOSERVO_CONFIG_DIR}")
