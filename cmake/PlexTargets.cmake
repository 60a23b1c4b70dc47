# plex_add_library(NAME <short> SOURCES ... [TORCH]) creates plex_<short> with alias
# plex::<short>, the project's warning flags, install rules and (with TORCH) the shared
# torch precompiled header.
function(plex_add_library short)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  set(target plex_${short})
  add_library(${target} ${ARG_SOURCES})
  add_library(plex::${short} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${short})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS})
  if(ARG_TORCH)
    plex_use_torch_pch(${target})
  endif()
  install(TARGETS ${target} EXPORT plexTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# All torch targets reuse one precompiled header (a torch TU costs ~20 s without it).
function(plex_use_torch_pch target)
  if(NOT TARGET plex_torch_pch)
    add_library(plex_torch_pch OBJECT ${PROJECT_SOURCE_DIR}/cmake/pch_dummy.cc)
    target_link_libraries(plex_torch_pch PUBLIC ${TORCH_LIBRARIES})
    target_precompile_headers(plex_torch_pch PUBLIC ${PROJECT_SOURCE_DIR}/plex/core/torch_pch.h)
    set_target_properties(plex_torch_pch PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  target_precompile_headers(${target} REUSE_FROM plex_torch_pch)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    # the shared PCH is built -fPIC; an executable's default -fPIE would make gcc reject it
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
endfunction()
