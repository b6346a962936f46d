# master: the master console (the surgeon's side). Pure logic (console.hpp: counts -> mm and
# deg, the velocity filter, switches -> dead-man / e-stop / mode requests, the unplug rules,
# calibration, the link's round trip from the servo status's echo: round_trip.hpp) tested
# without a device, and the Linux evdev input device (evdev_device.hpp,
# libevdev: find by name / phys / path, exclusive grab, unplug and reopen).
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)
add_library(endoservo_master
  src/console.cpp
  src/console_config.cpp
  src/round_trip.cpp
  src/evdev_device.cpp)
add_library(endoservo::master ALIAS endoservo_master)
target_include_directories(endoservo_master PUBLIC include)
target_link_libraries(endoservo_master
  PUBLIC endoservo::lcm_types endoservo::core
  PRIVATE PkgConfig::LIBEVDEV endoservo::warnings)
