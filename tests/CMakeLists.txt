find_package(GTest REQUIRED)
include(GoogleTest)

# plex_cli_test(<name> [EXIT <status>] [MATCH <regex>] [KEEP <path>] COMMAND <program> [args...]):
# a CLI test that checks the exit status (default 0) and the output, with no backtrace, and that
# KEEP still exists afterwards (cli_expect.cmake). A program that is a target of this project is
# replaced by its built file. (Arguments cannot contain ';': CMake would split them.)
function(plex_cli_test name)
  cmake_parse_arguments(T "" "EXIT;MATCH;KEEP" "COMMAND" ${ARGN})
  if(NOT DEFINED T_EXIT)
    set(T_EXIT 0)
  endif()
  list(POP_FRONT T_COMMAND program)
  if(TARGET ${program})
    set(program $<TARGET_FILE:${program}>)
  endif()
  set(match "")
  if(DEFINED T_MATCH)
    set(match "-DMATCH=${T_MATCH}")
  endif()
  if(DEFINED T_KEEP)
    list(APPEND match "-DKEEP=${T_KEEP}")
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DEXIT=${T_EXIT} ${match}
           -P ${PROJECT_SOURCE_DIR}/tests/cli_expect.cmake -- ${program} ${T_COMMAND})
endfunction()

# One test binary for the whole suite: linking LibTorch is slow, one link beats many.
add_executable(plex_tests
  test_main.cc
  golden.cc
  core/config_test.cc
  models/action_head_test.cc
  models/bc_rnn_test.cc
  models/decision_transformer_test.cc
  models/batched_matmul_test.cc
  models/dropout_test.cc
  models/gpt2_test.cc
  models/image_encoder_test.cc
  models/mlp_bc_test.cc
  models/onednn_linear_test.cc
  models/packed_convs_test.cc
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

# Files, hashing, pickles (core) and plots, statistics, results tables (report): torch-free, their own quick binary.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(plex_core_tests core/csv_test.cc core/files_test.cc core/phase_timer_test.cc core/pickle_test.cc report/plot_test.cc report/stats_test.cc)
target_link_libraries(plex_core_tests PRIVATE plex::report ${OpenCV_LIBS} GTest::gtest_main)
target_include_directories(plex_core_tests PRIVATE ${OpenCV_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR})
gtest_discover_tests(plex_core_tests DISCOVERY_TIMEOUT 60)

# `plex envs`: the task table, an expert check with a required rate, pictures and videos,
# bad input named with exit status 2
plex_cli_test(cli.envs_list MATCH "sawyer: 50 tasks: 5 ML45 test \\(target\\) tasks, 45 ML45 train tasks"
              COMMAND plex envs list)
plex_cli_test(cli.envs_check_targets MATCH "door-lock +test"
              COMMAND plex envs check --tasks ml45-test --episodes 4 --min-success 0.75
                      --csv ${CMAKE_CURRENT_BINARY_DIR}/envs_check.csv)
plex_cli_test(cli.envs_check_panda MATCH "NutAssemblySquare .*length min/median/max|PickPlaceCereal +- +[0-9.]+%"
              COMMAND plex-envs check --tasks panda --episodes 3 --min-success 0.66)
# `plex envs xml`: every task's scene as MJCF that MuJoCo's own mujoco-compile opens
plex_cli_test(cli.envs_xml_compiles MATCH "check_xml: [0-9]+ of [0-9]+ task scenes compile with mujoco-compile"
              COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/envs/check_xml.sh $<TARGET_FILE:plex-envs> ${CMAKE_CURRENT_BINARY_DIR}/envs_xml)
plex_cli_test(cli.envs_xml_needs_out EXIT 2 MATCH "envs xml --task: give --out FILE.xml"
              COMMAND plex-envs xml --task door-lock)
# a rate no expert reaches: the table is printed, the exit status is 1
plex_cli_test(cli.envs_check_below_rate_fails EXIT 1 MATCH "pick-place .* 0.0%.*1 task\\(s\\) below the required success rate 1.00"
              COMMAND plex envs check --tasks pick-place --episodes 2 --noise-std 3 --min-success 1)
plex_cli_test(cli.envs_render_png_and_video MATCH "wrote .*reach.png.*wrote .*reach.mp4 \\([0-9]+ frames\\)"
              COMMAND plex envs render --task reach --size 64 --out ${CMAKE_CURRENT_BINARY_DIR}/reach.png
                      --video ${CMAKE_CURRENT_BINARY_DIR}/reach.mp4)
plex_cli_test(cli.envs_unknown_task_is_named EXIT 2 MATCH "unknown task 'no-such-task'"
              COMMAND plex envs check --tasks reach,no-such-task)
plex_cli_test(cli.plex_envs_without_torch MATCH "reach +sawyer +train" COMMAND plex-envs list)

# The `plex` program: the paper instance's table, the finetuning share, and bad input.
set(PLEX_CONFIGS ${PROJECT_SOURCE_DIR}/experiments/configs)
plex_cli_test(cli.model_summary_paper MATCH "reference total +16,639,405.*obs_encoder \\(all rows\\) +11,197,088"
              COMMAND plex model-summary --config ${PLEX_CONFIGS}/metaworld_paper.yaml)
plex_cli_test(cli.model_summary_finetune MATCH "trainable: 5\\.55% of this model"
              COMMAND plex model-summary --config ${PLEX_CONFIGS}/metaworld_paper_finetune.yaml)
plex_cli_test(cli.model_summary_list MATCH "plex.*dt.*mlp_bc.*bc_rnn" COMMAND plex model-summary --list)
plex_cli_test(cli.model_summary_bc_rnn MATCH "model bc_rnn .*rnn +12,564,000.*total +35,033,251"
              COMMAND plex model-summary --config ${PLEX_CONFIGS}/bc_rnn_robosuite_paper.yaml)
plex_cli_test(cli.unknown_subcommand_fails EXIT 2 MATCH "unknown command .no-such-command. \\(commands: model-summary, overfit, envs"
              COMMAND plex no-such-command)
plex_cli_test(cli.missing_config_names_file EXIT 2 MATCH "/nonexistent/model.yaml: cannot open config file"
              COMMAND plex model-summary --config /nonexistent/model.yaml)
# a bad key must be reported with the file and the key path, with a non-zero exit
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_model.yaml "model:\n  planner: {layerz: 2}\n")
plex_cli_test(cli.bad_key_is_named EXIT 2 MATCH "bad_model.yaml: key 'model.planner.layerz': unknown key"
              COMMAND plex model-summary --config ${CMAKE_CURRENT_BINARY_DIR}/bad_model.yaml)
add_test(NAME cli.overfit_cpu_config
         COMMAND plex overfit --config ${PLEX_CONFIGS}/metaworld_cpu.yaml --steps 15 --batch 2)

# Hostile inputs (tests/reliability/README.md): each bad HDF5 file, config, --set, checkpoint, output
# path or number must exit 2 with a message naming the file/key/value, print no backtrace and destroy
# nothing; the table it generates must equal docs/reliability-cases.md (regenerate: --update-docs).
add_test(NAME reliability.bad_inputs
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/reliability/bad_inputs.py --plex $<TARGET_FILE:plex>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/reliability --table ${CMAKE_CURRENT_BINARY_DIR}/reliability-cases.md
                 --check-docs ${PROJECT_SOURCE_DIR}/docs/reliability-cases.md)
set_tests_properties(reliability.bad_inputs PROPERTIES TIMEOUT 600 PROCESSORS 2)

# Interruption at every write (tests/reliability/interrupt.py): gen-data, a training run and the
# EX stage of a tiny experiment killed at each fault point of the atomic writer, then rerun to
# the uninterrupted result, with nothing half-written under a final name.
add_test(NAME reliability.interrupt
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/reliability/interrupt.py --plex $<TARGET_FILE:plex>
                 --experiment $<TARGET_FILE:mw_generalization> --work ${CMAKE_CURRENT_BINARY_DIR}/interrupt)
set_tests_properties(reliability.interrupt PROPERTIES TIMEOUT 1500 PROCESSORS 2)

# Layering (docs/architecture.md): the deploy-only program, and probes that show the checks fail.
add_subdirectory(deploy_only)
add_subdirectory(distributed)
set(PLEX_PROBE ${CMAKE_CURRENT_BINARY_DIR}/layering_probe)
plex_cli_test(layering.upward_link_is_refused EXIT 1
              MATCH "layering: plex_deploy_probe \\(layer runtime\\) links plex::trainer_probe"
              COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/layering/upward_link -B ${PLEX_PROBE}_up
                      -DPLEX_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROBE_LAYER=runtime)
plex_cli_test(layering.forbidden_link_is_refused EXIT 1
              MATCH "layering: robot_probe must not link plex::trainer_probe, but it does"
              COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/layering/upward_link -B ${PLEX_PROBE}_forbid
                      -DPLEX_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROBE_LAYER=learning -DPROBE_FORBID=ON)
plex_cli_test(layering.allowed_links_pass MATCH "layering probe: no violation found"
              COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/layering/upward_link -B ${PLEX_PROBE}_ok
                      -DPLEX_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROBE_LAYER=learning)
plex_cli_test(layering.includes MATCH "layering: [0-9]+ files, [0-9]+ includes, no include from a higher layer"
              COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py ${PROJECT_SOURCE_DIR})
plex_cli_test(layering.includes_self_test MATCH "the 3 planted violations found"
              COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py --self-test)
# docs/img/architecture.dot is what `cmake --graphviz` says today (scripts/architecture-graph.sh)
add_test(NAME docs.architecture_graph_current COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/architecture-graph.sh --check)
