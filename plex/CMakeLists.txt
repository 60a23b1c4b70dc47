plex_add_library(core SOURCES core/config.cc DEPS yaml-cpp)

plex_add_library(models TORCH
  SOURCES
    models/action_head.cc
    models/batch.cc
    models/config.cc
    models/decision_transformer.cc
    models/executor.cc
    models/freezing.cc
    models/gpt2.cc
    models/image_encoder.cc
    models/mlp_bc.cc
    models/planner.cc
    models/policy.cc
    models/plex_model.cc
    models/position.cc
    models/reference_interop.cc
    models/registry.cc
    models/summary.cc
    models/synthetic.cc
  DEPS plex::core)

find_package(CLI11 QUIET)
add_executable(plex cli/main.cc)
plex_use_torch_pch(plex)
target_link_libraries(plex PRIVATE plex::models)
if(TARGET CLI11::CLI11)
  target_link_libraries(plex PRIVATE CLI11::CLI11)
endif()
install(TARGETS plex RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/plex
        FILES_MATCHING PATTERN "*.h")
