cmake_minimum_required(VERSION 3.18)
project(plex VERSION 0.5.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PLEX_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PLEX_BUILD_BENCH "Build the benchmarks in bench/" ON)

# ccache: precompiled headers need these sloppiness settings to be cacheable; paths are
# hashed relative to the source tree so another checkout (a git worktree) reuses the cache.
find_program(PLEX_CCACHE ccache)
if(PLEX_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime"
      "CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}"
      ${PLEX_CCACHE})
endif()

# A user with CUDA LibTorch points CMAKE_PREFIX_PATH (or Torch_DIR) at it; nothing below is
# CPU-specific.
find_package(Torch REQUIRED)
find_package(yaml-cpp REQUIRED)

include(GNUInstallDirs)
include(cmake/PlexTargets.cmake)
include(cmake/PlexSanitize.cmake)
# every target of the project: libraries, programs, tests, benchmarks
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
plex_create_torch_pch()

add_subdirectory(envs)
add_subdirectory(datasets)
add_subdirectory(plex)
add_subdirectory(experiments/metaworld_generalization)
add_subdirectory(experiments/robosuite_ablation)

if(PLEX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(PLEX_SANITIZE)
    add_subdirectory(tests/datasets_io)  # torch-free dataset tests, for scripts/check-sanitizers.sh
  endif()
endif()
if(PLEX_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# No library links a layer above its own (cmake/PlexTargets.cmake, docs/architecture.md).
plex_check_layers()

# --- install / export: find_package(plex) for experiment files outside the tree ---------
include(CMakePackageConfigHelpers)
install(EXPORT plexTargets NAMESPACE plex:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/plex)
configure_package_config_file(cmake/plexConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/plexConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/plex)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/plexConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/plexConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/plexConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/plex)
install(DIRECTORY experiments/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/plex/configs)
