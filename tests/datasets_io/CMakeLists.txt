# The torch-free dataset tests (Robomimic files, gen-data) as a binary of their own, for the
# sanitizer build (scripts/check-sanitizers.sh), which links no LibTorch. The same sources are
# part of plex_tests, where ctest runs them; this binary is not registered with ctest.
find_package(GTest REQUIRED)
add_executable(plex_datasets_io_tests ../datasets/robomimic_test.cc ../datasets/gen_data_test.cc
                                      ../datasets/frame_file_test.cc)
target_link_libraries(plex_datasets_io_tests PRIVATE plex::datasets_io GTest::gtest_main)
target_include_directories(plex_datasets_io_tests PRIVATE ${PROJECT_SOURCE_DIR})
