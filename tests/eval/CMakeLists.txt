# Evaluation tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/evaluator_test.cc)
target_link_libraries(plex_tests PRIVATE plex::eval)

# `plex eval`: a missing checkpoint is named, exit status 2
add_test(NAME cli.eval_missing_checkpoint_is_named
         COMMAND sh -c "$<TARGET_FILE:plex> eval /nonexistent/ckpt --task reach 2>&1; test $? -eq 2")
set_tests_properties(cli.eval_missing_checkpoint_is_named PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/ckpt")
