# Tests of the LCM types and the messaging layer.
add_executable(test_messaging_types test_lcm_types.cpp)
target_link_libraries(test_messaging_types PRIVATE endoservo::lcm_types GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_messaging_types DISCOVERY_TIMEOUT 60)
