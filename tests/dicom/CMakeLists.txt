# Tests of the DICOM library: files written in the tests with GDCM (dicom_test_files), read
# back by dicom::CineReader.
find_package(GDCM REQUIRED)
add_library(endoservo_dicom_test_files STATIC dicom_test_files.cpp)
target_include_directories(endoservo_dicom_test_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(endoservo_dicom_test_files SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
target_link_libraries(endoservo_dicom_test_files PUBLIC endoservo::opencv PRIVATE gdcmMSFF endoservo::warnings)

add_executable(test_dicom test_cine_reader.cpp)
target_link_libraries(test_dicom PRIVATE endoservo::dicom endoservo_dicom_test_files GTest::gtest_main
                      endoservo::warnings)
target_include_directories(test_dicom PRIVATE ${CMAKE_SOURCE_DIR}/tests/evaluation)
gtest_discover_tests(test_dicom DISCOVERY_TIMEOUT 60 PROPERTIES LABELS dicom)

# A DICOM run tracked with the same figures as the same frames in a folder, on the val_*
# sequences of ENDOSERVO_DATA_DIR; fails plainly when the folder is absent.
add_executable(test_dicom_tracking test_dicom_tracking.cpp)
target_link_libraries(test_dicom_tracking PRIVATE endoservo::evaluation endoservo::core
                      endoservo_dicom_test_files GTest::gtest_main endoservo::warnings)
target_include_directories(test_dicom_tracking PRIVATE ${CMAKE_SOURCE_DIR}/tests/evaluation)
target_compile_definitions(test_dicom_tracking PRIVATE ENDOSERVO_DATA_DIR="${ENDOSERVO_DATA_DIR}")
gtest_discover_tests(test_dicom_tracking DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "dicom;tracking" TIMEOUT 300)
