# evaluation: what judges the tracker offline: sequence folders, videos and DICOM cine runs, ground-truth box
# files, the OTB metrics (precision, success, AUC), precision and success plots (CSV, drawn into PNG by gnuplot), and
# a synthetic sequence generator with exact ground truth.
add_library(endoservo_evaluation
  src/errors.cpp
  src/box_io.cpp
  src/metrics.cpp
  src/sequence.cpp
  src/dicom_source.cpp
  src/plots.cpp
  src/gnuplot.cpp
  src/synthetic.cpp
  src/run.cpp)
add_library(endoservo::evaluation ALIAS endoservo_evaluation)
target_include_directories(endoservo_evaluation PUBLIC include)
target_link_libraries(endoservo_evaluation
  PUBLIC endoservo::tracking endoservo::dicom endoservo::opencv
  PRIVATE endoservo::warnings)
