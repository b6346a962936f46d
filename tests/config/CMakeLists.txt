# One truth for configuration: in-code defaults of config-backed structs equal config/*.yaml,
# and the one --set mechanism of every app (core::applyOverrides).
add_executable(test_shipped_config test_shipped_config.cpp test_overrides.cpp)
target_link_libraries(test_shipped_config PRIVATE endoservo::tracking endoservo::sim endoservo::axes endoservo::roadmap
                      endoservo_trackd_service GTest::gtest_main endoservo::warnings)
target_include_directories(test_shipped_config PRIVATE "${CMAKE_SOURCE_DIR}/apps/endoservo-trackd")
gtest_discover_tests(test_shipped_config)
