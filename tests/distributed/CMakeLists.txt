# Data-parallel training (docs/distributed.md): several `plex train` processes over loopback
# with Gloo, compared with one process by plex_compare_weights.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/group_test.cc)
target_link_libraries(plex_tests PRIVATE plex::distributed)

add_executable(plex_compare_weights compare_weights.cc)
plex_use_torch_pch(plex_compare_weights)
target_link_libraries(plex_compare_weights PRIVATE plex::checkpoint)

foreach(mode follow launch resume eval gen_data experiment faults)
  add_test(NAME distributed.${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/distributed.sh ${mode} $<TARGET_FILE:plex>
                   $<TARGET_FILE:plex_compare_weights> ${CMAKE_CURRENT_BINARY_DIR}/${mode} $<TARGET_FILE:mw_generalization>)
  set_tests_properties(distributed.${mode} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
