"""Imported by PLEX's heads for squashed Gaussian actions; the paper's deterministic action head never builds one."""


class TanhWrappedDistribution:
    def __init__(self, *_args, **_kwargs):
        raise NotImplementedError("TanhWrappedDistribution is not on PLEX's deterministic-head code path")
