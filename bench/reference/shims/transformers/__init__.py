"""Stand-in for the parts of Hugging Face transformers 4.30 (the version PLEX's setup.py pins) that
PLEX's trajectory_gpt2.GPT2Model uses. plex.py reaches the config as `transformers.GPT2Config`."""
from transformers.models.gpt2.configuration_gpt2 import GPT2Config

__all__ = ["GPT2Config"]
