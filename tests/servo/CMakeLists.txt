add_executable(test_servo test_servo.cpp test_servo_parts.cpp)
target_link_libraries(test_servo PRIVATE endoservo::servo GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_servo)
