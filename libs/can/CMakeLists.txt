# can: the SocketCAN layer. `can::Bus` (send/receive frames) with two implementations:
# SocketCanBus (CAN_RAW socket on can0/vcan0: filters, error frames, kernel timestamps, drop
# counter, interface down/up recovery, bus-off latch) and InProcessBus (in-memory broadcast bus
# for unit tests). Pure parts (frame text, kernel struct conversion, error-frame decoding,
# candump-style filters) are tested without a bus in tests/can.
#
# Real-bus tests. The development and CI kernels have no CAN, so tests that need a real bus run
# inside a qemu guest booted with Debian's kernel and vcan0/vcan1 up (scripts/vcan-guest.sh).
# Register such a test from any CMakeLists.txt (this file is processed before tests/ and apps/):
#
#   endoservo_add_vcan_test(NAME <test-name>
#                           COMMAND <executable-or-$<TARGET_FILE:tgt>> [args...]
#                           [TIMEOUT <seconds>]          # ctest timeout, default 120
#                           [WORKING_DIRECTORY <dir>]    # default: the current binary dir
#                           [CPUS <n>]                   # emulated CPUs, default 1
#                           [MEMORY_MB <mb>]             # guest memory, default 384
#                           [LABELS <label>...])         # added to the label "vcan"
#
# The command runs in the guest as root, in WORKING_DIRECTORY, with the host's file system
# read-only (writes go to a throw-away overlay) except the build tree, which is shared
# read-write; its stdout/stderr and exit code become the test's. Host programs (candump, cansend,
# cangen, ip, your test executables) run unchanged inside. Each test boots its own guest (about
# 3 s), so put a whole GoogleTest executable in one test rather than one test per case. The
# guest kernel and initramfs are built once into ${ENDOSERVO_GUEST_CACHE:-/var/cache/
# endoservo-guest} by the fixture test `vcan_guest_prepare` (or `scripts/vcan-guest.sh
# --prepare`), which every vcan test requires.
add_library(endoservo_can
  src/error.cpp
  src/frame.cpp
  src/kernel_frame.cpp
  src/filter.cpp
  src/error_frame.cpp
  src/in_process_bus.cpp
  src/socketcan_bus.cpp)
add_library(endoservo::can ALIAS endoservo_can)
target_include_directories(endoservo_can PUBLIC include)
target_link_libraries(endoservo_can
  PUBLIC endoservo::core Threads::Threads
  PRIVATE endoservo::warnings)

set(ENDOSERVO_VCAN_GUEST_SCRIPT "${CMAKE_SOURCE_DIR}/scripts/vcan-guest.sh"
    CACHE INTERNAL "Runs a command inside the qemu guest with vcan")

if(ENDOSERVO_BUILD_TESTS)
  # Builds (or finds in its cache) the guest kernel and initramfs once per ctest run, before any
  # vcan test boots a guest; a failure here is reported once, with the reason, instead of in
  # every real-bus test.
  add_test(NAME vcan_guest_prepare COMMAND "${ENDOSERVO_VCAN_GUEST_SCRIPT}" --prepare)
  set_tests_properties(vcan_guest_prepare PROPERTIES
    LABELS vcan FIXTURES_SETUP endoservo_vcan_guest TIMEOUT 600)
endif()

function(endoservo_add_vcan_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;TIMEOUT;WORKING_DIRECTORY;CPUS;MEMORY_MB" "COMMAND;LABELS")
  if(NOT arg_NAME OR NOT arg_COMMAND)
    message(FATAL_ERROR "endoservo_add_vcan_test: NAME and COMMAND are required")
  endif()
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "endoservo_add_vcan_test(${arg_NAME}): unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 120)
  endif()
  # Sanitized binaries in the emulated guest run several times slower.
  math(EXPR arg_TIMEOUT "${arg_TIMEOUT} * ${ENDOSERVO_TEST_WAIT_SCALE}")
  if(NOT arg_CPUS)
    set(arg_CPUS 1)
  endif()
  if(NOT arg_MEMORY_MB)
    set(arg_MEMORY_MB 384)
  endif()
  if(NOT arg_WORKING_DIRECTORY)
    set(arg_WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  endif()
  # The guest gets a few seconds less than ctest so that it reports its own timeout (with the
  # console log) before ctest kills it.
  math(EXPR guest_timeout "${arg_TIMEOUT} - 5")
  add_test(NAME ${arg_NAME}
    COMMAND "${ENDOSERVO_VCAN_GUEST_SCRIPT}"
            --cwd "${arg_WORKING_DIRECTORY}"
            --share "${CMAKE_BINARY_DIR}"
            --timeout ${guest_timeout}
            --cpus ${arg_CPUS}
            --memory ${arg_MEMORY_MB}
            -- ${arg_COMMAND})
  set_tests_properties(${arg_NAME} PROPERTIES
    LABELS "vcan;${arg_LABELS}"
    TIMEOUT ${arg_TIMEOUT}
    FIXTURES_REQUIRED endoservo_vcan_guest)
endfunction()
