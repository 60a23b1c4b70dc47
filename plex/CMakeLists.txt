plex_add_library(core LAYER ground
  SOURCES core/config.cc core/csv.cc core/error.cc core/files.cc core/hash.cc core/phase_timer.cc core/pickle.cc core/progress.cc core/runtime.cc core/version.cc
  DEPS yaml-cpp ${CMAKE_DL_LIBS})
# the one version number: project(VERSION) in the top-level CMakeLists.txt (only version.cc sees it)
set_source_files_properties(core/version.cc PROPERTIES COMPILE_DEFINITIONS PLEX_VERSION="${PROJECT_VERSION}")
# the dropout mask kernel vectorises only at -O3 (16x over torch's draws with AVX-512, 1.5x at -O2;
# plex/models/dropout.cc picks the instruction set at run time); -O3 does not match the PCH
set_source_files_properties(models/dropout.cc PROPERTIES COMPILE_OPTIONS -O3 SKIP_PRECOMPILE_HEADERS ON)

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
# plots and results tables: torch-free, OpenCV stays out of the headers
plex_add_library(report LAYER io SOURCES report/plot.cc report/stats.cc DEPS plex::core ${OpenCV_LIBS})
target_include_directories(plex_report PRIVATE ${OpenCV_INCLUDE_DIRS})

plex_add_library(models LAYER models TORCH
  SOURCES
    models/action_head.cc
    models/batch.cc
    models/bc_rnn.cc
    models/batched_matmul.cc
    models/config.cc
    models/decision_transformer.cc
    models/dropout.cc
    models/executor.cc
    models/freezing.cc
    models/gpt2.cc
    models/onednn_linear.cc
    models/packed_convs.cc
    models/image_encoder.cc
    models/mlp_bc.cc
    models/planner.cc
    models/policy.cc
    models/plex_model.cc
    models/position.cc
    models/reference_interop.cc
    models/torch_save.cc
    models/registry.cc
    models/summary.cc
    models/synthetic.cc
  DEPS plex::core)

find_package(nlohmann_json REQUIRED)
# a trained policy on its own: checkpoint files, closed-loop control, export. A robot-side
# program links plex::deploy and gets neither the trainer nor the dataset sampler
# (tests/deploy_only checks it).
plex_add_library(checkpoint LAYER runtime TORCH SOURCES checkpoint/checkpoint.cc
  DEPS plex::models PRIVATE nlohmann_json::nlohmann_json)
plex_add_library(deploy LAYER runtime TORCH SOURCES deploy/controller.cc
  DEPS plex::checkpoint plex::datasets_io plex::envs)
plex_add_library(export LAYER runtime TORCH SOURCES export/reference_checkpoint.cc export/torchscript.cc
  DEPS plex::checkpoint PRIVATE nlohmann_json::nlohmann_json)

# data parallelism on torch.distributed's c10d (docs/distributed.md): ProcessGroupGloo's header
# includes gloo's (Debian: libgloo-dev; the library itself is inside libtorch_cpu). A CUDA
# LibTorch brings ProcessGroupNCCL as well.
find_path(PLEX_GLOO_INCLUDE_DIR gloo/config.h)
if(NOT PLEX_GLOO_INCLUDE_DIR)
  message(FATAL_ERROR "gloo's headers (gloo/config.h) were not found: install libgloo-dev (bash scripts/install-deps.sh)")
endif()
plex_add_library(distributed LAYER runtime TORCH SOURCES distributed/group.cc distributed/launch.cc DEPS plex::core)
target_include_directories(plex_distributed PRIVATE ${PLEX_GLOO_INCLUDE_DIR})
if(TARGET torch_cuda OR TORCH_CUDA_LIBRARIES)
  # the define changes what the c10d headers declare, so this one file does without the shared PCH
  set_source_files_properties(distributed/group.cc PROPERTIES COMPILE_DEFINITIONS PLEX_WITH_NCCL SKIP_PRECOMPILE_HEADERS ON)
endif()

plex_add_library(training LAYER learning TORCH
  SOURCES
    training/config.cc
    training/trainer.cc
  DEPS plex::checkpoint plex::datasets plex::distributed plex::report nlohmann_json::nlohmann_json)
plex_add_library(eval LAYER learning TORCH SOURCES eval/evaluator.cc DEPS plex::deploy plex::datasets_io plex::distributed plex::envs_video)

# experiment protocols (the paper's experiments as library calls; experiments/ holds thin mains)
plex_add_library(experiment LAYER experiment TORCH
  SOURCES
    experiment/ablation.cc
    experiment/command.cc
    experiment/generalization.cc
    experiment/protocol.cc
    experiment/results.cc
  DEPS plex::training plex::eval plex::report)
# experiment/command.cc includes CLI11 (header-only, /usr/include like the `plex` program's)

find_package(CLI11 QUIET)
# subcommands that need no LibTorch live in their own library, shared by `plex` and `plex-envs`
add_library(plex_cli_envs STATIC cli/envs_cmd.cc cli/dispatch.cc)
target_link_libraries(plex_cli_envs PUBLIC plex::envs plex::envs_video)
target_include_directories(plex_cli_envs PUBLIC ${PROJECT_SOURCE_DIR})
if(TARGET CLI11::CLI11)
  target_link_libraries(plex_cli_envs PUBLIC CLI11::CLI11)
endif()

add_executable(plex cli/main.cc cli/data_cmd.cc cli/frames_cmd.cc cli/train_cmd.cc cli/export_cmd.cc cli/eval_cmd.cc cli/reference_cmd.cc)
plex_use_torch_pch(plex)
target_link_libraries(plex PRIVATE plex::models plex::datasets plex::training plex::export plex::eval plex_cli_envs)
add_executable(plex-envs cli/envs_main.cc)
target_link_libraries(plex-envs PRIVATE plex_cli_envs)
install(TARGETS plex plex-envs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/plex
        FILES_MATCHING PATTERN "*.h")
