# Real-bus tests (issue 4): on vcan0 inside the qemu guest (scripts/vcan-guest.sh), two
# endoservo-vdrive processes, the master (CanopenSlaveAxes) in the test or in realbus_terminal,
# candump recording the bus. One GoogleTest binary, one guest boot: each scenario starts its own
# processes. Label vcan (endoservo_add_vcan_test).
add_executable(realbus_terminal realbus_terminal.cpp)
target_link_libraries(realbus_terminal PRIVATE
  endoservo::axes endoservo::can endoservo::core CLI11::CLI11 endoservo::warnings)

add_executable(test_realbus test_realbus.cpp child_process.cpp candump_log.cpp)
target_link_libraries(test_realbus PRIVATE
  endoservo::axes endoservo::can endoservo::canopen endoservo::core GTest::gtest_main
  endoservo::warnings)
target_compile_definitions(test_realbus PRIVATE
  ENDOSERVO_VDRIVE_EXE="$<TARGET_FILE:endoservo-vdrive>"
  ENDOSERVO_REALBUS_TERMINAL_EXE="$<TARGET_FILE:realbus_terminal>")
add_dependencies(test_realbus endoservo-vdrive realbus_terminal)
endoservo_add_vcan_test(NAME realbus_vdrive
  COMMAND $<TARGET_FILE:test_realbus>
  TIMEOUT 180
  LABELS realbus)
