# Evaluation tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/evaluator_test.cc)
target_link_libraries(plex_tests PRIVATE plex::eval)

# `plex eval`: a missing checkpoint is named, exit status 2
plex_cli_test(cli.eval_missing_checkpoint_is_named EXIT 2 MATCH "/nonexistent/ckpt: no such checkpoint directory"
              COMMAND plex eval /nonexistent/ckpt --task reach)
