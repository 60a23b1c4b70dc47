# datasets/: Robomimic-format HDF5 readers and writers, data generation, sampling.
# Dataset tests are compiled into plex_tests (see ../tests/datasets/CMakeLists.txt).
# the project enables only CXX, so FindHDF5 probes through the C++ wrapper; we use the C API
find_package(HDF5 REQUIRED COMPONENTS CXX)

# torch-free: HDF5 readers/writers and data generation (needs only the task suites)
plex_add_library(datasets_io
  SOURCES
    hdf5.cc
    robomimic.cc
    mw_layout.cc
    gen_data.cc
    returns.cc
  DEPS plex::core plex::envs ${HDF5_LIBRARIES})
target_include_directories(plex_datasets_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(plex_datasets_io PUBLIC ${HDF5_DEFINITIONS})

# torch: trajectory store, window sampler, batch loader, embedding cache
plex_add_library(datasets
  SOURCES
    config.cc
    store.cc
    sampler.cc
    embedding_cache.cc
  DEPS plex::datasets_io plex::models)
find_package(nlohmann_json REQUIRED)
target_link_libraries(plex_datasets PRIVATE nlohmann_json::nlohmann_json)  # env_args / metadata JSON
# The shared torch PCH is created by the first target that asks for it; this directory is
# configured before plex/, so ask at the end of the top-level directory instead (otherwise the
# PCH would move here and every torch object of the project would be rebuilt).
if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.19)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL plex_use_torch_pch plex_datasets)
else()
  plex_use_torch_pch(plex_datasets)
endif()

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/datasets
        FILES_MATCHING PATTERN "*.h")
