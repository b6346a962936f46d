# dicom: C-arm cine runs read from DICOM files (multi-frame XA or RF, uncompressed), through
# GDCM (libgdcm-dev, Debian 12): the frames as 8-bit grey, the frame time, and the pixel
# spacing in mm with the tags it came from. Every bad file is a dicom::DicomError naming the
# file and what is wrong with it.
find_package(GDCM REQUIRED)
add_library(endoservo_dicom
  src/error.cpp
  src/tags.cpp
  src/cine_reader.cpp)
add_library(endoservo::dicom ALIAS endoservo_dicom)
target_include_directories(endoservo_dicom PUBLIC include)
# GDCM's headers stay private: the interface speaks cv::Mat and plain numbers.
target_link_libraries(endoservo_dicom
  PUBLIC endoservo::core endoservo::opencv
  PRIVATE gdcmMSFF endoservo::warnings)
target_include_directories(endoservo_dicom SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
