# TorchScript export tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/reference_checkpoint_test.cc
                                  ${CMAKE_CURRENT_SOURCE_DIR}/torchscript_test.cc)
target_link_libraries(plex_tests PRIVATE plex::export)

# `plex export` end to end: a gtest writes a checkpoint and the actions Act returns for some
# inputs, the CLI exports the checkpoint, Python (python3-torch) runs the export on the same
# inputs and compares. A bad checkpoint path is a user error (exit 2) naming the path.
set(PLEX_EXPORT_TMP ${CMAKE_CURRENT_BINARY_DIR}/export_cli)
add_test(NAME export.cli_write_checkpoint
         COMMAND sh -c "rm -rf ${PLEX_EXPORT_TMP} && PLEX_EXPORT_TEST_DIR=${PLEX_EXPORT_TMP} $<TARGET_FILE:plex_tests> --gtest_filter=ExportFiles.*")
set_tests_properties(export.cli_write_checkpoint PROPERTIES FIXTURES_SETUP export_checkpoint ENVIRONMENT "OMP_NUM_THREADS=1")
plex_cli_test(export.cli_export MATCH "wrote .*policy.pt .*forward\\(images: List\\[Tensor\\].*timesteps +\\[B,T\\] int64"
              COMMAND plex export ${PLEX_EXPORT_TMP}/ckpt --out ${PLEX_EXPORT_TMP}/policy.pt)
set_tests_properties(export.cli_export PROPERTIES FIXTURES_REQUIRED export_checkpoint FIXTURES_SETUP export_file)
plex_cli_test(export.python_parity MATCH "python parity OK"
              COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_export.py ${PLEX_EXPORT_TMP}/policy.pt ${PLEX_EXPORT_TMP}/inputs.pt)
set_tests_properties(export.python_parity PROPERTIES FIXTURES_REQUIRED "export_checkpoint;export_file")
plex_cli_test(export.cli_bad_checkpoint EXIT 2 MATCH "no_such_ckpt: no such checkpoint directory"
              COMMAND plex export ${CMAKE_CURRENT_BINARY_DIR}/no_such_ckpt --out ${CMAKE_CURRENT_BINARY_DIR}/x.pt)
# the output may not be a directory, nor the checkpoint itself: nothing is replaced
plex_cli_test(export.cli_out_is_the_checkpoint EXIT 2 MATCH "--out .*export_cli/ckpt: would overwrite the input"
              KEEP ${PLEX_EXPORT_TMP}/ckpt/model.pt
              COMMAND plex export ${PLEX_EXPORT_TMP}/ckpt --out ${PLEX_EXPORT_TMP}/ckpt)
set_tests_properties(export.cli_out_is_the_checkpoint PROPERTIES FIXTURES_REQUIRED export_checkpoint)

# `plex import-reference` / `export-reference` on a state_dict with every key and shape of a
# real checkpoint of the authors' code (random values), in both torch.save formats: each
# tensor comes back bit-identical, a changed alias is refused, --strict makes every key.
# The script exits non-zero on any failure (no output pattern: the exit status decides).
add_test(NAME export.reference_roundtrip
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference_roundtrip.py $<TARGET_FILE:plex>
                 ${PROJECT_SOURCE_DIR}/tests/data/golden/reference_paper_mw_state_dict_shapes.json
                 ${PROJECT_SOURCE_DIR}/experiments/configs/metaworld_paper.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/reference_roundtrip)
set_tests_properties(export.reference_roundtrip PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
