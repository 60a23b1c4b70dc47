# Dataset tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/robomimic_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/sampler_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/embedding_cache_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/gen_data_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/model_batch_test.cc
)
target_link_libraries(plex_tests PRIVATE plex::datasets)

# The CLI: gen-data on the registered reach task, then inspect the file it wrote.
set(PLEX_DATA_TMP ${CMAKE_CURRENT_BINARY_DIR}/cli_data)
plex_cli_test(cli.data_gen_and_inspect
              MATCH "wrote .*reach.hdf5.*demos: 2.*env_name.*reach.*obs/corner_image  \\([0-9]+, 16, 16, 3\\)  uint8.*mask train: 1 demos.*checked all 2 demos"
              COMMAND sh -c "rm -rf ${PLEX_DATA_TMP} && $<TARGET_FILE:plex> gen-data --tasks reach --episodes 2 --image-size 16 --max-steps 20 --out ${PLEX_DATA_TMP} --no-progress && $<TARGET_FILE:plex> data inspect ${PLEX_DATA_TMP}/reach.hdf5")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_hdf5.hdf5 "<html>404</html>")
plex_cli_test(cli.data_inspect_bad_file EXIT 2 MATCH "not_hdf5.hdf5: not an HDF5 file"
              COMMAND plex data inspect ${CMAKE_CURRENT_BINARY_DIR}/not_hdf5.hdf5)
