# The layering check that runs in CI: a deploy-only program, linked with plex::deploy alone.
# Configuring fails if plex::deploy reaches the trainer or the dataset sampler, directly or
# through another library (plex_forbid_links in cmake/PlexTargets.cmake).
add_executable(plex_deploy_only deploy_only_main.cc)
plex_use_torch_pch(plex_deploy_only)
target_link_libraries(plex_deploy_only PRIVATE plex::deploy)
plex_forbid_links(plex_deploy_only plex::training plex::datasets plex::eval plex::experiment)
plex_cli_test(layering.deploy_only_program MATCH "deploy-only: 6 actions of 2 values from"
              COMMAND plex_deploy_only)
