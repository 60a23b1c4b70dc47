"""Stand-in for PLEX-Metaworld: PLEX imports it for creating environments and reading its hdf5
datasets; the harness needs neither (it supplies the robot's dims and in-memory trajectories)."""
