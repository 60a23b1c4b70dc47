"""Observation-modality registry, the rgb frame processor and the random-crop helpers."""
import numpy as np
import torch

# observation key -> modality name ('rgb', 'depth', 'low_dim'), set by initialize_obs_utils_with_obs_specs
OBS_KEYS_TO_MODALITIES = None
# class-name registries that obs_encoder_factory resolves 'VisualCore' / 'CropRandomizer' through;
# robomimic.models.base_nets fills them when it defines those classes
OBS_ENCODER_CORES = {"None": None}
OBS_RANDOMIZERS = {"None": None}


def initialize_obs_utils_with_obs_specs(obs_modality_specs):
    global OBS_KEYS_TO_MODALITIES
    specs = [obs_modality_specs] if isinstance(obs_modality_specs, dict) else obs_modality_specs
    keys_to_modalities = {}
    for spec in specs:
        for modalities in spec.values():
            for modality, keys in modalities.items():
                for key in keys:
                    assert keys_to_modalities.setdefault(key, modality) == modality, key
    OBS_KEYS_TO_MODALITIES = keys_to_modalities


def process_frame(frame, channel_dim, scale):
    """uint8 HWC numpy frame(s) -> float32 CHW in [0, 1]: astype(float32), divide by scale, clip,
    transpose. The result is a transposed view, as in robomimic; PLEX's process_images stacks the
    frames, which makes them contiguous."""
    assert frame.shape[-1] == channel_dim
    frame = frame.astype(np.float32)
    frame /= scale
    frame = frame.clip(0.0, 1.0)
    lead = list(range(frame.ndim - 3))
    return frame.transpose(lead + [frame.ndim - 1, frame.ndim - 3, frame.ndim - 2])


class Modality:
    """A modality's processor is its default one unless set_obs_processor installed a custom one
    (PLEX installs a resize-then-default processor for rgb)."""
    name = None
    _custom_obs_processor = None

    @classmethod
    def set_obs_processor(cls, processor=None):
        cls._custom_obs_processor = processor

    @classmethod
    def _default_obs_processor(cls, obs):
        raise NotImplementedError

    @classmethod
    def process_obs(cls, obs):
        processor = cls._custom_obs_processor or cls._default_obs_processor
        return processor(obs)


class ImageModality(Modality):
    name = "rgb"

    @classmethod
    def _default_obs_processor(cls, obs):
        return process_frame(obs, channel_dim=3, scale=255.0)


class DepthModality(Modality):
    """PLEX installs a depth processor too, but the Meta-World runs have no depth images."""
    name = "depth"


OBS_MODALITY_CLASSES = {m.name: m for m in (ImageModality, DepthModality)}


def process_obs(obs, obs_modality=None, obs_key=None):
    assert obs_modality is not None or obs_key is not None
    if obs_key is not None:
        obs_modality = OBS_KEYS_TO_MODALITIES[obs_key]
    return OBS_MODALITY_CLASSES[obs_modality].process_obs(obs)


def crop_image_from_indices(images, crop_indices, crop_height, crop_width):
    """images [..., C, H, W], crop_indices [..., N, 2] (top-left row, col) -> crops [..., N, C, CH, CW].
    Like robomimic this gathers through a flat pixel index per crop rather than slicing, so the cost
    (an int64 index of N*C*CH*CW per image and a gather) matches the library's."""
    assert crop_indices.shape[-1] == 2 and images.shape[:-3] == crop_indices.shape[:-2]
    c, h, w = images.shape[-3:]
    n = crop_indices.shape[-2]
    assert (crop_indices[..., 0] >= 0).all().item() and (crop_indices[..., 0] < h - crop_height).all().item()
    assert (crop_indices[..., 1] >= 0).all().item() and (crop_indices[..., 1] < w - crop_width).all().item()
    rows = torch.arange(crop_height, device=images.device)
    cols = torch.arange(crop_width, device=images.device)
    window = rows[:, None] * w + cols[None, :]                                 # [CH, CW]
    corner = crop_indices[..., 0] * w + crop_indices[..., 1]                   # [..., N]
    index = (corner[..., None, None] + window).flatten(-2)                     # [..., N, CH*CW]
    index = index.unsqueeze(-2).expand(*index.shape[:-1], c, index.shape[-1])  # [..., N, C, CH*CW]
    source = images.unsqueeze(-4).expand(*images.shape[:-3], n, c, h, w).flatten(-2)
    crops = torch.gather(source, -1, index)
    return crops.reshape(*crops.shape[:-1], crop_height, crop_width)


def sample_random_image_crops(images, crop_height, crop_width, num_crops, pos_enc=False):
    """num_crops crops per image at corners drawn as long(rand * (size - crop)), i.e. 0..size-crop-1."""
    assert not pos_enc, "PLEX uses pos_enc=False"
    h, w = images.shape[-2:]
    lead = images.shape[:-3]
    rows = ((h - crop_height) * torch.rand(*lead, num_crops, device=images.device)).long()
    cols = ((w - crop_width) * torch.rand(*lead, num_crops, device=images.device)).long()
    corners = torch.stack((rows, cols), dim=-1)
    return crop_image_from_indices(images, corners, crop_height, crop_width), corners
