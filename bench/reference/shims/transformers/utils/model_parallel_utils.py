"""Only GPT2Model.parallelize (multi-GPU model parallelism) uses these; PLEX never calls it."""
from transformers.modeling_utils import _unused

assert_device_map = _unused("assert_device_map")
get_device_map = _unused("get_device_map")
