"""Stand-in for tqdm: the same iteration without the progress bar."""


def tqdm(iterable=None, *_args, **_kwargs):
    return iterable


def trange(*args, **_kwargs):
    return range(*args)
