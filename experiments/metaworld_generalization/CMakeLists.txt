# The paper's Meta-World generalisation experiment: a thin main over plex::experiment.
add_executable(mw_generalization main.cc)
plex_use_torch_pch(mw_generalization)
target_link_libraries(mw_generalization PRIVATE plex::experiment)
