# datasets/: two layers in two folders (docs/architecture.md).
#   io/        torch-free: HDF5, Robomimic-format files, the Meta-World layout, data generation,
#              returns (layer io: below the models; the sanitizer build and the workers use it)
#   sampling/  LibTorch: trajectory store, window sampler, batch loader, embedding cache
#              (layer learning: it builds models::Batch and runs encoders)
# Their tests are compiled into plex_tests (see ../tests/datasets/CMakeLists.txt).
# the project enables only CXX, so FindHDF5 probes through the C++ wrapper; we use the C API
find_package(HDF5 REQUIRED COMPONENTS CXX)
find_package(nlohmann_json REQUIRED)
# the writer deflates chunks itself (hdf5.h: EncodeDataset) with the zlib HDF5 uses; linked by
# path like HDF5, so the installed package config needs no find_dependency
find_package(ZLIB REQUIRED)
# frame files store each image as a zstd frame (io/frame_file.h); found by path for the same reason
find_library(ZSTD_LIBRARY NAMES zstd REQUIRED)
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)

plex_add_library(datasets_io LAYER io
  SOURCES
    io/hdf5.cc
    io/robomimic.cc
    io/mw_layout.cc
    io/frame_file.cc
    io/gen_data.cc
    io/returns.cc
  DEPS plex::core plex::envs ${HDF5_LIBRARIES} ${ZLIB_LIBRARIES} ${ZSTD_LIBRARY})
target_include_directories(plex_datasets_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_include_directories(plex_datasets_io PRIVATE ${ZLIB_INCLUDE_DIRS} ${ZSTD_INCLUDE_DIR})
target_compile_definitions(plex_datasets_io PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(plex_datasets_io PRIVATE nlohmann_json::nlohmann_json)

plex_add_library(datasets LAYER learning TORCH
  SOURCES
    sampling/config.cc
    sampling/store.cc
    sampling/sampler.cc
    sampling/embedding_cache.cc
    sampling/pixels.cc
  DEPS plex::datasets_io plex::models)
# the pixel loops vectorise only at -O3 (sampling/pixels.h); -O3 does not match the PCH
set_source_files_properties(sampling/pixels.cc PROPERTIES COMPILE_OPTIONS -O3 SKIP_PRECOMPILE_HEADERS ON)
target_link_libraries(plex_datasets PRIVATE nlohmann_json::nlohmann_json)  # env_args / metadata JSON

# installed as include/plex/datasets/...; consumers keep writing #include "datasets/..."
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/plex/datasets
        FILES_MATCHING PATTERN "*.h")
target_include_directories(plex_datasets_io PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/plex>)
