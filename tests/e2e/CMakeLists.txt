# End-to-end scenarios of the closed loop with the simulator (the servo app's own loop code).
add_executable(test_e2e_sim test_e2e_sim.cpp)
target_link_libraries(test_e2e_sim PRIVATE endoservo::harness GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_e2e_sim PRIVATE
  ENDOSERVO_E2E_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios.yaml")
gtest_discover_tests(test_e2e_sim DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The same loop over the real CANopen stack and virtual drives on an in-process bus, in real
# time (a few seconds per scenario).
add_executable(test_e2e_canopen test_e2e_canopen.cpp)
target_link_libraries(test_e2e_canopen PRIVATE endoservo::harness GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_e2e_canopen PRIVATE
  ENDOSERVO_E2E_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios.yaml")
gtest_discover_tests(test_e2e_canopen DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# On the real SocketCAN bus (vcan0) inside the qemu guest.
add_executable(test_e2e_vcan test_e2e_vcan.cpp)
target_link_libraries(test_e2e_vcan PRIVATE endoservo::harness GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_e2e_vcan PRIVATE
  ENDOSERVO_E2E_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios.yaml")
# Label deadline: its assertions need the emulated guest to keep the terminal's 50 ms heartbeat,
# which a sanitized build cannot (SANITIZE=... scripts/run-tests.sh leaves these out, saying so).
endoservo_add_vcan_test(NAME e2e_vcan COMMAND $<TARGET_FILE:test_e2e_vcan> TIMEOUT 90 LABELS deadline)

# lcm-logger records a run, lcm-logplayer replays it into the app's --replay mode (in a private
# network namespace for LCM multicast).
add_executable(test_e2e_replay test_e2e_replay.cpp)
target_link_libraries(test_e2e_replay PRIVATE endoservo::lcm_types PkgConfig::LCM GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_e2e_replay PRIVATE
  ENDOSERVO_E2E_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  ENDOSERVO_E2E_REPLAY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/lcm_replay.sh"
  ENDOSERVO_NETNS_RUN="${CMAKE_SOURCE_DIR}/scripts/netns-run.sh"
  ENDOSERVO_SERVO_APP="$<TARGET_FILE:endoservo-servo>")
add_dependencies(test_e2e_replay endoservo-servo)
# Label deadline: the live loop's periods must keep to the recorded stamps within 2 % of the
# commands, which a sanitized build's slowdown does not keep.
gtest_discover_tests(test_e2e_replay DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS deadline)
