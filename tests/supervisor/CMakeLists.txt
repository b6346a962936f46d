add_executable(test_supervisor test_supervisor.cpp)
target_link_libraries(test_supervisor PRIVATE endoservo::supervisor GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_supervisor)
