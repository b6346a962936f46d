# The MR brake: pure parts (CiA 401 codec, level -> output, watchdog, module setup) and the
# virtual CiA 401 I/O module on the in-process bus, on the host. The real endoservo-brake on
# vcan0 runs in the qemu guest (tests/hardware: hardware_brake).
add_executable(test_brake test_brake.cpp)
target_link_libraries(test_brake PRIVATE endoservo::brake endoservo::vdrive endoservo::can GTest::gtest_main
  endoservo::warnings)
gtest_discover_tests(test_brake TEST_PREFIX "brake.")
