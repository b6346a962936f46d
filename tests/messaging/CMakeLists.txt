# Tests of the LCM types and the messaging layer (deterministic: memq:// and file://), and the
# integration tests over UDP multicast in a network namespace of their own.
add_executable(test_messaging_types test_lcm_types.cpp test_wire_check.cpp)
target_link_libraries(test_messaging_types PRIVATE endoservo::messaging GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_messaging_types DISCOVERY_TIMEOUT 60)

add_executable(test_messaging test_bus.cpp test_frame_codec.cpp test_messaging_config.cpp)
target_link_libraries(test_messaging PRIVATE endoservo::messaging GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_messaging DISCOVERY_TIMEOUT 60)
