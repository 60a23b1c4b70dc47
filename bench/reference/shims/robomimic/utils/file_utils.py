"""Imported by PLEX.util.data for reading robomimic hdf5 metadata, which Meta-World data does not use."""
