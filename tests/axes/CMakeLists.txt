# Axes tests: pure (unit conversion, rate limiting, config) and CanopenSlaveAxes against two
# virtual CiA 402 drives (libs/vdrive) on the in-process bus.
add_executable(test_axes test_units_limits.cpp)
target_link_libraries(test_axes PRIVATE endoservo::axes GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_axes TEST_PREFIX "axes.")

add_executable(test_axes_vdrive test_axes_vdrive.cpp)
target_link_libraries(test_axes_vdrive PRIVATE endoservo::axes endoservo::vdrive GTest::gtest_main
                      endoservo::warnings)
# Each case runs drives in real time for up to a few seconds; run them one process each so
# ctest -j spreads them.
gtest_discover_tests(test_axes_vdrive TEST_PREFIX "axes_vdrive." PROPERTIES TIMEOUT 60)


# The bring-up tool endoservo-axes on vcan0 inside the qemu guest: every subcommand against the
# drives of an endoservo-vdrive process, candump recording, the tool killed mid-jog. (The
# master's own real-bus scenarios are tests/realbus.)
add_executable(test_axes_vcan test_axes_vcan.cpp)
target_link_libraries(test_axes_vcan PRIVATE endoservo::core GTest::gtest_main
                      endoservo::warnings)
target_compile_definitions(test_axes_vcan PRIVATE
  ENDOSERVO_VDRIVE_EXE="$<TARGET_FILE:endoservo-vdrive>"
  ENDOSERVO_AXES_EXE="$<TARGET_FILE:endoservo-axes>")
add_dependencies(test_axes_vcan endoservo-vdrive endoservo-axes)
endoservo_add_vcan_test(NAME axes_vcan COMMAND $<TARGET_FILE:test_axes_vcan> TIMEOUT 120)
