# Tests of the CAN layer. test_can: pure functions and the in-process bus, on the host (plus the
# check that SocketCanBus reports a kernel without CAN clearly). test_can_vcan: the real
# SocketCAN socket against candump/cansend/cangen on vcan, inside the qemu guest.
add_executable(test_can
  test_frame.cpp
  test_filter.cpp
  test_error_frame.cpp
  test_in_process_bus.cpp
  test_socketcan_host.cpp)
target_link_libraries(test_can PRIVATE endoservo::can GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_can)

# The host check runs in the guest too, where it takes the "kernel has CAN" branch.
add_executable(test_can_vcan test_can_vcan.cpp test_socketcan_host.cpp)
target_link_libraries(test_can_vcan PRIVATE endoservo::can GTest::gtest_main endoservo::warnings)
endoservo_add_vcan_test(NAME can_vcan COMMAND $<TARGET_FILE:test_can_vcan> TIMEOUT 120)

# The guest script itself (runs on the host and boots two guests).
add_test(NAME vcan_guest_script
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/test_vcan_guest.sh" "${ENDOSERVO_VCAN_GUEST_SCRIPT}"
          "${CMAKE_CURRENT_BINARY_DIR}/vcan_guest_scratch")
set_tests_properties(vcan_guest_script PROPERTIES
  LABELS vcan TIMEOUT 120 FIXTURES_REQUIRED endoservo_vcan_guest)

# Send->receive latency on the in-process bus and on vcan (a figure, not a test; run it in the
# guest with `scripts/vcan-guest.sh -- <build>/bin/bench_can vcan0`).
add_executable(bench_can bench_can.cpp)
target_link_libraries(bench_can PRIVATE endoservo::can endoservo::warnings)

# A checkout under /tmp (hidden in the guest by its own tmpfs) works as one anywhere else.
# (test_shipped_config is defined in tests/config; the generator expression resolves it later.)
add_test(NAME vcan_guest_checkout_tmp
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/test_vcan_guest_checkout_tmp.sh" "${CMAKE_SOURCE_DIR}"
          $<TARGET_FILE:test_shipped_config>)
set_tests_properties(vcan_guest_checkout_tmp PROPERTIES
  LABELS vcan TIMEOUT 180 FIXTURES_REQUIRED endoservo_vcan_guest)
