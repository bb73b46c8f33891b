add_executable(obsfm_simulate_flight simulate_flight.cc)
target_link_libraries(obsfm_simulate_flight PRIVATE obsfm_synthetic CLI11::CLI11)

add_executable(obsfm_bench_pairs bench/bench_pairs.cc)
target_link_libraries(obsfm_bench_pairs PRIVATE obsfm_pipeline obsfm_synthetic CLI11::CLI11)
set_target_properties(obsfm_bench_pairs PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_features bench/bench_features.cc)
target_link_libraries(obsfm_bench_features PRIVATE obsfm_matching obsfm_io opencv_imgproc)
set_target_properties(obsfm_bench_features PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_sift_homography bench/bench_sift_homography.cc)
target_link_libraries(obsfm_bench_sift_homography PRIVATE obsfm_matching obsfm_io
                      opencv_imgproc opencv_imgcodecs)
set_target_properties(obsfm_bench_sift_homography PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_compare_models bench/compare_models.cc)
target_link_libraries(obsfm_compare_models PRIVATE obsfm_sfm obsfm_io)
set_target_properties(obsfm_compare_models PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_mapper bench/bench_mapper.cc)
target_link_libraries(obsfm_bench_mapper PRIVATE obsfm_testing_sfm obsfm_io CLI11::CLI11)
set_target_properties(obsfm_bench_mapper PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_render_block render_block.cc)
target_link_libraries(obsfm_render_block PRIVATE obsfm_synthetic CLI11::CLI11)

add_executable(obsfm_bench_blur bench/bench_blur.cc)
target_link_libraries(obsfm_bench_blur PRIVATE obsfm_host CLI11::CLI11)
set_target_properties(obsfm_bench_blur PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_sift bench/bench_sift.cc)
target_link_libraries(obsfm_bench_sift PRIVATE obsfm_host obsfm_feature obsfm_util
                      opencv_features2d opencv_imgproc CLI11::CLI11)
set_target_properties(obsfm_bench_sift PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_matching bench/bench_matching.cc)
target_link_libraries(obsfm_bench_matching PRIVATE obsfm_host obsfm_matching
                      obsfm_testing opencv_features2d opencv_imgproc CLI11::CLI11)
set_target_properties(obsfm_bench_matching PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)

add_executable(obsfm_bench_bundle_adjustment bench/bench_bundle_adjustment.cc)
target_link_libraries(obsfm_bench_bundle_adjustment PRIVATE obsfm_sfm obsfm_io CLI11::CLI11)
set_target_properties(obsfm_bench_bundle_adjustment PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/tools/bench)
