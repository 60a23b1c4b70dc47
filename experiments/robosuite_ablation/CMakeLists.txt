# The paper's positional-encoding ablation (Robosuite, Figure 3): a thin main over plex::experiment.
add_executable(rs_ablation main.cc)
plex_use_torch_pch(rs_ablation)
target_link_libraries(rs_ablation PRIVATE plex::experiment)
