"""Star-imported by PLEX.util.data for read_trajs (hdf5 loading), which the harness replaces."""
