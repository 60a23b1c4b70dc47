# Experiment protocols: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/generalization_test.cc
                                  ${CMAKE_CURRENT_SOURCE_DIR}/ablation_test.cc
                                  ${CMAKE_CURRENT_SOURCE_DIR}/results_test.cc)
target_link_libraries(plex_tests PRIVATE plex::experiment)
