# Deployment API tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/controller_test.cc)
target_link_libraries(plex_tests PRIVATE plex::deploy)
