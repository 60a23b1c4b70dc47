# Benchmarks print figures; they are not tests and do not run in CI.
# Their flags are parsed with CLI11 (header-only, like the `plex` program's: plex/CMakeLists.txt).
find_package(CLI11 QUIET)
function(plex_bench_cli target)
  if(TARGET CLI11::CLI11)
    target_link_libraries(${target} PRIVATE CLI11::CLI11)
  endif()
endfunction()

add_executable(bench_model_step bench_model_step.cc)
plex_use_torch_pch(bench_model_step)
target_link_libraries(bench_model_step PRIVATE plex::models)
target_compile_definitions(bench_model_step PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_envs bench_envs.cc)
target_link_libraries(bench_envs PRIVATE plex::envs)

# Datasets: windows/s, resident memory, planner batches with and without the embedding cache.
add_executable(bench_datasets bench_datasets.cc)
plex_use_torch_pch(bench_datasets)
target_link_libraries(bench_datasets PRIVATE plex::datasets)
target_compile_definitions(bench_datasets PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Training: optimiser steps/s per stage (EX, PL with and without the embedding cache, FT, BC).
add_executable(bench_training bench_training.cc)
plex_use_torch_pch(bench_training)
target_link_libraries(bench_training PRIVATE plex::training)
target_compile_definitions(bench_training PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Deployment: ms per action, incremental embeddings vs re-encoding the window.
add_executable(bench_deploy bench_deploy.cc)
plex_use_torch_pch(bench_deploy)
target_link_libraries(bench_deploy PRIVATE plex::deploy)
target_compile_definitions(bench_deploy PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Evaluation: env steps/s with batched inference over num_envs and threads.
add_executable(bench_eval bench_eval.cc)
plex_use_torch_pch(bench_eval)
target_link_libraries(bench_eval PRIVATE plex::eval)
target_compile_definitions(bench_eval PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

foreach(b bench_model_step bench_envs bench_datasets bench_training bench_deploy bench_eval)
  plex_bench_cli(${b})
endforeach()
