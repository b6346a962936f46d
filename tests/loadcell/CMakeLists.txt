# The load cell: pure parts (CiA 404 codec, scaling, status, silence) and the virtual CiA 404
# amplifier on the in-process bus, on the host. The real endoservo-loadcell on vcan0 runs in
# the qemu guest (tests/hardware: hardware_loadcell).
add_executable(test_loadcell test_loadcell.cpp)
target_link_libraries(test_loadcell PRIVATE endoservo::loadcell endoservo::vdrive endoservo::can GTest::gtest_main
  endoservo::warnings)
gtest_discover_tests(test_loadcell TEST_PREFIX "loadcell.")
