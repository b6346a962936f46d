# endoservo: control-terminal software of a master-slave endovascular robot.
# Layout: libs/<concern> (one library per concern), apps/<tool> (thin executables),
# lcm_types/ (message definitions, generated into the build tree), tests/ (GoogleTest +
# benchmarks). Each subfolder with a CMakeLists.txt is picked up below, so adding a library or
# an app does not touch this file.
cmake_minimum_required(VERSION 3.25)
project(endoservo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Public tracking sequences with ground truth (not part of the repository). Tests and
# benchmarks that need them report plainly when the folder is absent.
set(ENDOSERVO_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the public tracking sequences (otb_crossing, vot2014_car, ...)")
get_filename_component(ENDOSERVO_DATA_DIR "${ENDOSERVO_DATA_DIR}" ABSOLUTE)
if(EXISTS "${ENDOSERVO_DATA_DIR}")
  message(STATUS "endoservo: tracking sequences at ${ENDOSERVO_DATA_DIR}")
else()
  message(WARNING "endoservo: ENDOSERVO_DATA_DIR=${ENDOSERVO_DATA_DIR} does not exist; "
                  "the tests and benchmarks on public sequences will fail with a message saying so. "
                  "Pass -DENDOSERVO_DATA_DIR=/path/to/shared/data.")
endif()

option(ENDOSERVO_BUILD_TESTS "Build the tests and benchmarks" ON)

# Hardening builds (README "Hardening: fuzzing, sanitizers"), each in a folder of its own:
#   ENDOSERVO_SANITIZE=address,undefined (or thread): everything built with those sanitizers,
#     for `SANITIZE=... scripts/run-tests.sh` (build-asan / build-tsan).
#   ENDOSERVO_FUZZ=ON (clang): libraries instrumented for libFuzzer, tests/fuzz builds the
#     fuzz_* targets (scripts/fuzz.sh, build-fuzz).
set(ENDOSERVO_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
option(ENDOSERVO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(ENDOSERVO_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
elseif(ENDOSERVO_SANITIZE)
  # -fno-sanitize-recover: a UBSan finding fails the test instead of scrolling by.
  add_compile_options(-fsanitize=${ENDOSERVO_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${ENDOSERVO_SANITIZE})
endif()
# Tests that wait for another process (a guest's boot, an app's start-up error) multiply their
# waits by this (target_compile_definitions ENDOSERVO_TEST_WAIT_SCALE=...): sanitized binaries
# run several times slower, most of all in the emulated guest.
if(ENDOSERVO_SANITIZE)
  set(ENDOSERVO_TEST_WAIT_SCALE 5)
else()
  set(ENDOSERVO_TEST_WAIT_SCALE 1)
endif()

# Warnings on for our own targets only (third-party headers are included as SYSTEM).
add_library(endoservo_warnings INTERFACE)
target_compile_options(endoservo_warnings INTERFACE -Wall -Wextra -Wpedantic)
add_library(endoservo::warnings ALIAS endoservo_warnings)

# --- third-party packages, all from Debian 12 --------------------------------------------
find_package(VISP REQUIRED)
find_package(OpenCV 4 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
if(ENDOSERVO_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  include(GoogleTest)
  if(ENDOSERVO_SANITIZE)
    # A sanitized test binary takes longer to start (shadow memory, the OpenCV/ViSP libraries'
    # relocations under ASan): listing its tests within GoogleTest's default 5 s failed the
    # build on a loaded machine. A later DISCOVERY_TIMEOUT of 120 s overrides the callers'.
    macro(gtest_discover_tests target)
      _gtest_discover_tests(${target} ${ARGN} DISCOVERY_TIMEOUT 120)
    endmacro()
  endif()
endif()

# ViSP 3.5 exports plain variables; wrap them in one imported target so libraries link a target.
add_library(endoservo_visp INTERFACE)
target_include_directories(endoservo_visp SYSTEM INTERFACE ${VISP_INCLUDE_DIRS})
target_link_libraries(endoservo_visp INTERFACE ${VISP_LIBRARIES})
add_library(endoservo::visp ALIAS endoservo_visp)

add_library(endoservo_opencv INTERFACE)
target_include_directories(endoservo_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(endoservo_opencv INTERFACE ${OpenCV_LIBS})
add_library(endoservo::opencv ALIAS endoservo_opencv)

# Where the built binaries land, so tests and scripts find them in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(ENDOSERVO_CONFIG_DIR "${CMAKE_SOURCE_DIR}/config")

if(ENDOSERVO_BUILD_TESTS)
  enable_testing()
endif()

# Every subfolder with a CMakeLists.txt; target_link_libraries resolves names at generation
# time, so the order among libraries does not matter.
function(endoservo_add_subdirectories parent)
  file(GLOB children LIST_DIRECTORIES true "${CMAKE_SOURCE_DIR}/${parent}/*")
  list(SORT children)
  foreach(child IN LISTS children)
    if(IS_DIRECTORY "${child}" AND EXISTS "${child}/CMakeLists.txt")
      add_subdirectory("${child}")
    endif()
  endforeach()
endfunction()

if(EXISTS "${CMAKE_SOURCE_DIR}/lcm_types/CMakeLists.txt")
  add_subdirectory(lcm_types)
endif()
endoservo_add_subdirectories(libs)
endoservo_add_subdirectories(apps)
if(ENDOSERVO_BUILD_TESTS)
  endoservo_add_subdirectories(tests)
endif()
