# Master console: the pure logic (no device) on the host; the real endoservo-master reading
# /dev/uinput devices runs in the qemu guest (tests/hardware).
add_executable(test_master test_console.cpp test_round_trip.cpp)
target_link_libraries(test_master PRIVATE endoservo::master GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_master TEST_PREFIX "master.")
