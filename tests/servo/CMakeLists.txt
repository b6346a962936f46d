add_executable(test_servo test_servo.cpp)
target_link_libraries(test_servo PRIVATE endoservo::servo GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_servo)
