"""transformers' docstring decorators only edit __doc__; computation is unaffected, so these return
the function unchanged. ModelOutput is the dict-and-attribute output container."""
import dataclasses
from collections import OrderedDict


def _keep(*_args, **_kwargs):
    return lambda fn: fn


add_start_docstrings = _keep
add_start_docstrings_to_model_forward = _keep
add_code_sample_docstrings = _keep
replace_return_docstrings = _keep


class ModelOutput(OrderedDict):
    """A dataclass output that also reads as a dict of its non-None fields: PLEX indexes
    outputs['last_hidden_state']."""

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if value is not None:
                self[field.name] = value
