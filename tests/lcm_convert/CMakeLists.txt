# The message <-> domain maps of libs/lcm_convert: every enumerator both ways, every wire code
# either mapped or rejected (and the messaging layer's validation agreeing), messages round trip.
add_executable(test_lcm_convert test_lcm_convert.cpp)
target_link_libraries(test_lcm_convert PRIVATE endoservo::lcm_convert endoservo::messaging
                      GTest::gtest_main endoservo::warnings)
target_include_directories(test_lcm_convert PRIVATE "${CMAKE_SOURCE_DIR}/tests/messaging")
gtest_discover_tests(test_lcm_convert)
