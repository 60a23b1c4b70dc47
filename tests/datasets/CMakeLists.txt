# Dataset tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/robomimic_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/sampler_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/embedding_cache_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/gen_data_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/model_batch_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/frame_file_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/store_test.cc
)
target_link_libraries(plex_tests PRIVATE plex::datasets)

# The CLI: gen-data on the registered reach task, then inspect the file it wrote.
set(PLEX_DATA_TMP ${CMAKE_CURRENT_BINARY_DIR}/cli_data)
plex_cli_test(cli.data_gen_and_inspect
              MATCH "wrote .*reach.hdf5.*demos: 2.*env_name.*reach.*obs/corner_image  \\([0-9]+, 16, 16, 3\\)  uint8.*mask train: 1 demos.*checked all 2 demos"
              COMMAND sh -c "rm -rf ${PLEX_DATA_TMP} && $<TARGET_FILE:plex> gen-data --tasks reach --episodes 2 --image-size 16 --max-steps 20 --out ${PLEX_DATA_TMP} --no-progress && $<TARGET_FILE:plex> data inspect ${PLEX_DATA_TMP}/reach.hdf5")
# `plex frames`: frame files written, checked, kept when up to date, and stale once the HDF5
# file changes (exit 2, the rebuild command named).
set(PLEX_FRAMES_TMP ${CMAKE_CURRENT_BINARY_DIR}/cli_frames)
plex_cli_test(cli.frames_write_check_stale EXIT 2
              MATCH "wrote .*reach.hdf5.frames \\(2 trajectories.*reach.hdf5.frames: ok \\(2 trajectories, keys corner_image.*skipped .*reach.hdf5.frames \\(up to date\\).*reach.hdf5.frames: stale: it was made from .*rebuild it with `plex frames --data .*reach.hdf5`"
              COMMAND sh -c "rm -rf ${PLEX_FRAMES_TMP} && $<TARGET_FILE:plex> gen-data --tasks reach --episodes 2 --image-size 16 --max-steps 20 --out ${PLEX_FRAMES_TMP} --no-progress && $<TARGET_FILE:plex> frames --data ${PLEX_FRAMES_TMP} && $<TARGET_FILE:plex> frames --data ${PLEX_FRAMES_TMP} --check && $<TARGET_FILE:plex> frames --data ${PLEX_FRAMES_TMP}/reach.hdf5 && touch ${PLEX_FRAMES_TMP}/reach.hdf5 && $<TARGET_FILE:plex> frames --data ${PLEX_FRAMES_TMP} --check")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/not_hdf5.hdf5 "<html>404</html>")
plex_cli_test(cli.data_inspect_bad_file EXIT 2 MATCH "not_hdf5.hdf5: not an HDF5 file"
              COMMAND plex data inspect ${CMAKE_CURRENT_BINARY_DIR}/not_hdf5.hdf5)
