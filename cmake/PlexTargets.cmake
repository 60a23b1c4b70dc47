# Library helpers and the layering rule (docs/architecture.md).
#
# Layers, bottom to top. A library may link libraries of its own layer or of a layer below;
# plex_check_layers() (called at the end of the top-level CMakeLists.txt) fails the configure
# step when one links a layer above it.
#   ground      plex::core                      torch-free: errors, files, configs, hashing, CSV
#   io          plex::report, plex::envs,       torch-free: plots and statistics, the MuJoCo
#               plex::envs_video,               suites, episode pictures and videos, Robomimic
#               plex::datasets_io               HDF5 files and data generation
#   models      plex::models                    torch::nn modules, model configs, registry
#   runtime     plex::checkpoint, plex::deploy, a trained policy on its own: checkpoint files,
#               plex::export,                   closed-loop control, TorchScript export; c10d
#               plex::distributed               process groups for data-parallel training
#   learning    plex::datasets, plex::training, window sampling and the embedding cache, the
#               plex::eval                      trainer, evaluation in the task suites
#   experiment  plex::experiment                the paper's protocols
set(PLEX_LAYERS ground io models runtime learning experiment)

# plex_add_library(<short> LAYER <layer> SOURCES ... [DEPS ...] [TORCH]) creates plex_<short>
# with alias plex::<short>, install rules and (with TORCH) the shared torch precompiled header.
function(plex_add_library short)
  cmake_parse_arguments(ARG "TORCH" "LAYER" "SOURCES;DEPS" ${ARGN})
  list(FIND PLEX_LAYERS "${ARG_LAYER}" layer_index)
  if(layer_index LESS 0)
    message(FATAL_ERROR "plex_add_library(${short}): LAYER '${ARG_LAYER}' is not one of: ${PLEX_LAYERS}")
  endif()
  set(target plex_${short})
  add_library(${target} ${ARG_SOURCES})
  add_library(plex::${short} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${short} PLEX_LAYER ${ARG_LAYER})
  set_property(GLOBAL APPEND PROPERTY PLEX_LIBRARIES ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  if(ARG_TORCH)
    plex_use_torch_pch(${target})
  endif()
  install(TARGETS ${target} EXPORT plexTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# The plex library a link item names (plex::x or plex_x), or "" for anything else.
function(_plex_library_of item out)
  set(lib "")
  if(TARGET "${item}")
    get_target_property(aliased "${item}" ALIASED_TARGET)
    if(aliased)
      set(item ${aliased})
    endif()
    get_target_property(layer "${item}" PLEX_LAYER)
    if(layer)
      set(lib ${item})
    endif()
  endif()
  set(${out} "${lib}" PARENT_SCOPE)
endfunction()

# The plex libraries `target` links directly (alias names resolved to plex_<short>).
function(_plex_direct_libraries target out)
  set(libs "")
  get_target_property(deps ${target} LINK_LIBRARIES)
  if(deps)
    foreach(dep IN LISTS deps)
      _plex_library_of("${dep}" lib)
      if(lib)
        list(APPEND libs ${lib})
      endif()
    endforeach()
  endif()
  set(${out} "${libs}" PARENT_SCOPE)
endfunction()

# Every plex library that `target` links, directly or through others.
function(plex_linked_libraries target out)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue t)
    _plex_direct_libraries(${t} libs)
    foreach(lib IN LISTS libs)
      if(NOT lib IN_LIST seen)
        list(APPEND seen ${lib})
        list(APPEND queue ${lib})
      endif()
    endforeach()
  endwhile()
  set(${out} "${seen}" PARENT_SCOPE)
endfunction()

# Fails the configure step when a plex library links a library of a higher layer. Writes
# <build>/plex_layers.txt ("target layer" per line), which scripts/architecture_graph.py reads.
function(plex_check_layers)
  get_property(libs GLOBAL PROPERTY PLEX_LIBRARIES)
  set(table "")
  foreach(lib IN LISTS libs)
    get_target_property(layer ${lib} PLEX_LAYER)
    string(APPEND table "${lib} ${layer}\n")
    list(FIND PLEX_LAYERS ${layer} li)
    _plex_direct_libraries(${lib} deps)
    foreach(dep IN LISTS deps)
      get_target_property(dlayer ${dep} PLEX_LAYER)
      list(FIND PLEX_LAYERS ${dlayer} di)
      if(di GREATER li)
        get_target_property(name ${dep} EXPORT_NAME)
        message(FATAL_ERROR "layering: ${lib} (layer ${layer}) links plex::${name} (layer ${dlayer}, above it); "
                            "see docs/architecture.md")
      endif()
    endforeach()
  endforeach()
  file(WRITE ${CMAKE_BINARY_DIR}/plex_layers.txt "${table}")
endfunction()

# plex_forbid_links(<target> <library>...): fails the configure step when `target` links any
# of the libraries, directly or through others (for example a deploy-only program and the trainer).
function(plex_forbid_links target)
  plex_linked_libraries(${target} linked)
  foreach(forbidden IN LISTS ARGN)
    _plex_library_of(${forbidden} lib)
    if(lib AND lib IN_LIST linked)
      message(FATAL_ERROR "layering: ${target} must not link ${forbidden}, but it does (it links: ${linked})")
    endif()
  endforeach()
endfunction()

# All torch targets reuse one precompiled header (a torch TU costs ~20 s without it), made
# once by plex_create_torch_pch() before any subdirectory asks for it.
function(plex_create_torch_pch)
  add_library(plex_torch_pch OBJECT ${PROJECT_SOURCE_DIR}/cmake/pch_dummy.cc)
  target_link_libraries(plex_torch_pch PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(plex_torch_pch PUBLIC ${PROJECT_SOURCE_DIR}/cmake/torch_pch.h)
  set_target_properties(plex_torch_pch PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

function(plex_use_torch_pch target)
  target_precompile_headers(${target} REUSE_FROM plex_torch_pch)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    # the shared PCH is built -fPIC; an executable's default -fPIE would make gcc reject it
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
endfunction()
