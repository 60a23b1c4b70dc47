# Training tests: compiled into the single plex_tests binary.
target_sources(plex_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/trainer_test.cc ${CMAKE_CURRENT_SOURCE_DIR}/stage_configs_test.cc)
target_link_libraries(plex_tests PRIVATE plex::training)

# `plex train` end to end on a tiny generated task file, then an exact --resume.
set(PLEX_TRAIN_TMP ${CMAKE_CURRENT_BINARY_DIR}/cli_train)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tiny_run.yaml "
model:
  hidden: 16
  obs: {kind: image, image: {cameras: [corner], image_size: 16, crop_size: 12, trunk: light,
                             light_channels: 4, keypoints: 4, feature_dim: 8}}
  planner: {layers: 1, heads: 2, context: 4}
  executor: {layers: 1, heads: 2, context: 4}
data:
  context: 4
  batch_size: 4
  valid_fraction: 0.5
  threads: 1
  datasets: [{path: ${PLEX_TRAIN_TMP}/data/reach.hdf5, modality: visuomotor}]
train: {stage: ex, iterations: 2, steps_per_iteration: 3, warmup_steps: 2, valid_batches: 1, log_every: 1}
")
plex_cli_test(cli.train_stop_and_resume
              MATCH "stopped after step 4.*resumed from .*latest at step 3 \\(iteration 1\\).*\\[ex\\] iter 2/2 step 6/6 loss [0-9.]+ grounded.*trained ex: 2 iterations"
              COMMAND sh -c "rm -rf ${PLEX_TRAIN_TMP} && $<TARGET_FILE:plex> gen-data --tasks reach --episodes 2 --image-size 16 --max-steps 12 --out ${PLEX_TRAIN_TMP}/data --no-progress && $<TARGET_FILE:plex> train --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_run.yaml --out ${PLEX_TRAIN_TMP}/run --set train.lr=1e-3 --stop-after 4 && $<TARGET_FILE:plex> train --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_run.yaml --out ${PLEX_TRAIN_TMP}/run --set train.lr=1e-3 --resume && test -f ${PLEX_TRAIN_TMP}/run/loss.png")
set_tests_properties(cli.train_stop_and_resume PROPERTIES FIXTURES_SETUP cli_train_run)
plex_cli_test(cli.train_bad_override_is_named EXIT 2 MATCH "tiny_run.yaml \\(with --set train.stagee=ex\\): key 'train.stagee': unknown key"
              COMMAND plex train --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_run.yaml --out ${PLEX_TRAIN_TMP}/bad --set train.stagee=ex)
# a second run into the same directory, without --resume or --overwrite, is refused
plex_cli_test(cli.train_into_used_dir_is_refused EXIT 2 MATCH "run: the run directory is not empty; pass --resume"
              COMMAND plex train --config ${CMAKE_CURRENT_BINARY_DIR}/tiny_run.yaml --out ${PLEX_TRAIN_TMP}/run --set train.lr=1e-3)
set_tests_properties(cli.train_into_used_dir_is_refused PROPERTIES FIXTURES_REQUIRED cli_train_run)

# The shipped one-per-stage run configs (experiments/train/) run in the README's order.
plex_cli_test(cli.shipped_stage_configs_run MATCH "stage_configs: ex, pl \\(from ex\\), ft \\(from pl\\) and bc trained"
              COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stage_configs.sh $<TARGET_FILE:plex> ${PROJECT_SOURCE_DIR}
                      ${CMAKE_CURRENT_BINARY_DIR}/stage_configs)
