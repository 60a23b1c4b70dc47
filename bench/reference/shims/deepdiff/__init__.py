"""Stand-in for deepdiff: PLEX compares env metadata across hdf5 files with it while loading data."""


class DeepDiff:
    def __init__(self, *_args, **_kwargs):
        raise NotImplementedError("DeepDiff is only used while loading hdf5 data")
