# Axes tests: pure (unit conversion, rate limiting, config) and CanopenSlaveAxes against two
# virtual CiA 402 drives (libs/vdrive) on the in-process bus.
add_executable(test_axes test_units_limits.cpp)
target_link_libraries(test_axes PRIVATE endoservo::axes GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_axes)

add_executable(test_axes_vdrive test_axes_vdrive.cpp)
target_link_libraries(test_axes_vdrive PRIVATE endoservo::axes endoservo::vdrive GTest::gtest_main
                      endoservo::warnings)
# Each case runs drives in real time for up to a few seconds; run them one process each so
# ctest -j spreads them.
gtest_discover_tests(test_axes_vdrive PROPERTIES TIMEOUT 60)
