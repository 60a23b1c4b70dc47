from torch import nn


class R3M(nn.Module):
    def __init__(self, *_args, **_kwargs):
        raise NotImplementedError("R3M encoders are not on PLEX's Meta-World code path")
