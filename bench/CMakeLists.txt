# Benchmarks print figures; they are not tests and do not run in CI.
# Their flags are parsed with CLI11 (header-only, like the `plex` program's: plex/CMakeLists.txt).
find_package(CLI11 QUIET)

# plex_add_bench(<name> <library> [TORCH]): bench/<name>.cc linked with one plex library.
function(plex_add_bench name library)
  cmake_parse_arguments(ARG "TORCH" "" "" ${ARGN})
  add_executable(${name} ${name}.cc)
  if(ARG_TORCH)
    plex_use_torch_pch(${name})
  endif()
  target_link_libraries(${name} PRIVATE ${library})
  target_compile_definitions(${name} PRIVATE PLEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET CLI11::CLI11)
    target_link_libraries(${name} PRIVATE CLI11::CLI11)
  endif()
endfunction()

plex_add_bench(bench_model_step plex::models TORCH)  # forward + backward time per training step
plex_add_bench(bench_envs plex::envs)                # env steps/s with and without rendering
plex_add_bench(bench_datasets plex::datasets TORCH)  # windows/s, memory, planner batches with / without the cache
plex_add_bench(bench_training plex::training TORCH)  # optimiser steps/s per stage (EX, PL +- cache, FT, BC)
plex_add_bench(bench_deploy plex::deploy TORCH)      # ms per action, incremental embeddings vs re-encoding
plex_add_bench(bench_eval plex::eval TORCH)          # env steps/s with batched inference over envs and threads
plex_add_bench(bench_distributed plex::training TORCH)  # data-parallel EX steps at 1, 2, ... processes
plex_add_bench(bench_trunk plex::models TORCH)       # SGEMM peak and the image trunk's share of it
plex_add_bench(bench_gen_data plex::datasets_io)    # gen-data episodes/s at 1, 2, ... worker threads
