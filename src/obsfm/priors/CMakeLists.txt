obsfm_add_library(obsfm_priors
  SRCS attitude.cc rig.cc pos_reader.cc exif_reader.cc camera_pose.cc
       footprint.cc image_priors.cc gcp_reader.cc
       gcp_positions.cc readout_table.cc
  DEPS obsfm_geometry obsfm_scene obsfm_image obsfm_util fmt::fmt nlohmann_json::nlohmann_json exiv2lib
       opencv_core opencv_imgcodecs PROJ::proj)

foreach(test attitude_test rig_test pos_reader_test exif_reader_test
             camera_pose_test footprint_test image_priors_test
             gcp_reader_test gcp_positions_test readout_table_test)
  obsfm_add_test(priors ${test} SRCS ${test}.cc DEPS obsfm_priors opencv_calib3d)
endforeach()
