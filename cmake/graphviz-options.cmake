# CMakeGraphVizOptions for scripts/architecture-graph.sh: the project's own libraries and
# programs, without tests, benchmarks, the layering probes or external libraries.
set(GRAPHVIZ_GRAPH_NAME "plex")
set(GRAPHVIZ_EXTERNAL_LIBS FALSE)
set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)
set(GRAPHVIZ_GENERATE_DEPENDERS FALSE)
set(GRAPHVIZ_IGNORE_TARGETS "plex_tests;plex_.*_tests;bench_.*;plex_torch_pch;.*_fuzz")
