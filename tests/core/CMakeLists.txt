add_executable(test_core test_config.cpp test_length_config.cpp test_log.cpp)
target_link_libraries(test_core PRIVATE endoservo::core GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_core)
