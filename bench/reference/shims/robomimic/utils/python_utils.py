import inspect
from copy import deepcopy


def extract_class_init_kwargs_from_dict(cls, dic, copy=False):
    """The entries of `dic` that name parameters of cls.__init__ (robomimic filters config kwargs so)."""
    params = list(inspect.signature(cls.__init__).parameters)[1:]
    subset = {k: dic[k] for k in params if k in dic}
    return deepcopy(subset) if copy else subset
