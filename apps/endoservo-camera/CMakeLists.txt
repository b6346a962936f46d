# endoservo-camera: publishes frames on LCM from an image folder, a video file, a V4L2 camera or
# the synthetic sequence generator, paced in real time.
add_executable(endoservo-camera main.cpp)
target_link_libraries(endoservo-camera PRIVATE
  endoservo::messaging endoservo::evaluation endoservo::dicom endoservo::lcm_convert endoservo::core CLI11::CLI11 endoservo::warnings)
