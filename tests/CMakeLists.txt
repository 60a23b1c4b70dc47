find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary for the whole suite: linking LibTorch is slow, one link beats many.
add_executable(plex_tests
  test_main.cc
  golden.cc
  core/config_test.cc
  models/action_head_test.cc
  models/bc_rnn_test.cc
  models/decision_transformer_test.cc
  models/gpt2_test.cc
  models/image_encoder_test.cc
  models/mlp_bc_test.cc
  models/plex_behaviour_test.cc
  models/plex_model_test.cc
  models/shipped_configs_test.cc
  models/torch_save_test.cc
)
plex_use_torch_pch(plex_tests)
target_link_libraries(plex_tests PRIVATE plex::models GTest::gtest)
target_include_directories(plex_tests PRIVATE ${PROJECT_SOURCE_DIR})
# The golden tensors live in the repository (tests/data/golden, PROVENANCE.md); a missing file fails its test.
target_compile_definitions(plex_tests PRIVATE
  PLEX_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data/golden"
  PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_subdirectory(datasets)
add_subdirectory(training)
add_subdirectory(export)
add_subdirectory(experiment)
add_subdirectory(deploy)
add_subdirectory(eval)
gtest_discover_tests(plex_tests DISCOVERY_TIMEOUT 120 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")

# The task suites have their own torch-free test binary: quick to build, no LibTorch link.
add_executable(plex_envs_tests envs/sawyer_env_test.cc envs/panda_env_test.cc)
target_link_libraries(plex_envs_tests PRIVATE plex::envs GTest::gtest_main)
gtest_discover_tests(plex_envs_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1")

# Plots, statistics and results tables: torch-free, so their own quick binary too.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(plex_core_tests core/pickle_test.cc core/plot_test.cc core/stats_test.cc)
target_link_libraries(plex_core_tests PRIVATE plex::report ${OpenCV_LIBS} GTest::gtest_main)
target_include_directories(plex_core_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
gtest_discover_tests(plex_core_tests DISCOVERY_TIMEOUT 60)

# `plex envs`: the task table, an expert check with a required rate, pictures and videos,
# bad input named with exit status 2
add_test(NAME cli.envs_list COMMAND plex envs list)
set_tests_properties(cli.envs_list PROPERTIES PASS_REGULAR_EXPRESSION "sawyer: 50 tasks: 5 ML45 test \\(target\\) tasks, 45 ML45 train tasks")
add_test(NAME cli.envs_check_targets
         COMMAND plex envs check --tasks ml45-test --episodes 4 --min-success 0.75 --csv ${CMAKE_CURRENT_BINARY_DIR}/envs_check.csv)
set_tests_properties(cli.envs_check_targets PROPERTIES PASS_REGULAR_EXPRESSION "door-lock +test")
add_test(NAME cli.envs_check_panda
         COMMAND plex-envs check --tasks panda --episodes 3 --min-success 0.66)
set_tests_properties(cli.envs_check_panda PROPERTIES PASS_REGULAR_EXPRESSION "NutAssemblySquare .*length min/median/max|PickPlaceCereal +- +[0-9.]+%")
add_test(NAME cli.envs_render_png_and_video
         COMMAND plex envs render --task reach --size 64 --out ${CMAKE_CURRENT_BINARY_DIR}/reach.png
                 --video ${CMAKE_CURRENT_BINARY_DIR}/reach.mp4)
set_tests_properties(cli.envs_render_png_and_video PROPERTIES PASS_REGULAR_EXPRESSION "wrote .*reach.png.*wrote .*reach.mp4 \\([0-9]+ frames\\)")
add_test(NAME cli.envs_unknown_task_is_named
         COMMAND sh -c "$<TARGET_FILE:plex> envs check --tasks reach,no-such-task 2>&1; test $? -eq 2")
set_tests_properties(cli.envs_unknown_task_is_named PROPERTIES PASS_REGULAR_EXPRESSION "unknown task 'no-such-task'")
add_test(NAME cli.plex_envs_without_torch COMMAND plex-envs list)
set_tests_properties(cli.plex_envs_without_torch PROPERTIES PASS_REGULAR_EXPRESSION "reach +sawyer +train")

# The `plex` program: the paper instance's table, the finetuning share, and bad input.
set(PLEX_CONFIGS ${PROJECT_SOURCE_DIR}/experiments/configs)
add_test(NAME cli.model_summary_paper
         COMMAND plex model-summary --config ${PLEX_CONFIGS}/metaworld_paper.yaml)
set_tests_properties(cli.model_summary_paper PROPERTIES PASS_REGULAR_EXPRESSION
  "reference total +16,639,405.*obs_encoder \\(all rows\\) +11,197,088")
add_test(NAME cli.model_summary_finetune
         COMMAND plex model-summary --config ${PLEX_CONFIGS}/metaworld_paper_finetune.yaml)
set_tests_properties(cli.model_summary_finetune PROPERTIES PASS_REGULAR_EXPRESSION "trainable: 5\\.55% of this model")
add_test(NAME cli.model_summary_list COMMAND plex model-summary --list)
set_tests_properties(cli.model_summary_list PROPERTIES PASS_REGULAR_EXPRESSION "plex.*dt.*mlp_bc.*bc_rnn")
add_test(NAME cli.model_summary_bc_rnn
         COMMAND plex model-summary --config ${PLEX_CONFIGS}/bc_rnn_robosuite_paper.yaml)
set_tests_properties(cli.model_summary_bc_rnn PROPERTIES PASS_REGULAR_EXPRESSION
  "model bc_rnn .*rnn +12,564,000.*total +35,033,251")
add_test(NAME cli.unknown_subcommand_fails COMMAND plex no-such-command)
set_tests_properties(cli.unknown_subcommand_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.missing_config_names_file COMMAND plex model-summary --config /nonexistent/model.yaml)
set_tests_properties(cli.missing_config_names_file PROPERTIES WILL_FAIL TRUE)
# a bad key must be reported with the file and the key path, with a non-zero exit
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_model.yaml "model:\n  planner: {layerz: 2}\n")
add_test(NAME cli.bad_key_is_named
         COMMAND sh -c "$<TARGET_FILE:plex> model-summary --config ${CMAKE_CURRENT_BINARY_DIR}/bad_model.yaml 2>&1; test $? -eq 2")
set_tests_properties(cli.bad_key_is_named PROPERTIES PASS_REGULAR_EXPRESSION "bad_model.yaml: key 'model.planner.layerz': unknown key")
add_test(NAME cli.overfit_cpu_config
         COMMAND plex overfit --config ${PLEX_CONFIGS}/metaworld_cpu.yaml --steps 15 --batch 2)
