find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary for the whole suite: linking LibTorch is slow, one link beats many.
add_executable(plex_tests
  test_main.cc
  golden.cc
  core/config_test.cc
  models/action_head_test.cc
  models/decision_transformer_test.cc
  models/gpt2_test.cc
  models/image_encoder_test.cc
  models/mlp_bc_test.cc
  models/plex_behaviour_test.cc
  models/plex_model_test.cc
)
plex_use_torch_pch(plex_tests)
target_link_libraries(plex_tests PRIVATE plex::models GTest::gtest)
target_include_directories(plex_tests PRIVATE ${PROJECT_SOURCE_DIR})
# Where the golden tensors live; tests skip loudly (not silently pass) when missing.
target_compile_definitions(plex_tests PRIVATE
  PLEX_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/../shared/golden"
  PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(plex_tests DISCOVERY_TIMEOUT 120 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
