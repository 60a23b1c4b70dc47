"""The visual encoder pieces PLEX configures: VisualCore = ResNet18Conv -> SpatialSoftmax(32 keypoints)
-> Flatten -> Linear(64, 64), and CropRandomizer. Module layout (VisualCore's backbone, pool, nets
attributes; ResNet18Conv's nets) matches robomimic's so that state_dict keys match a real checkpoint."""
import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from torchvision import models as vision_models

import robomimic.utils.obs_utils as ObsUtils
from robomimic.utils.python_utils import extract_class_init_kwargs_from_dict


class Module(nn.Module):
    def output_shape(self, input_shape=None):
        raise NotImplementedError


class ConvBase(Module):
    def forward(self, inputs):
        x = self.nets(inputs)
        # robomimic checks every output against output_shape()
        expected = list(self.output_shape(list(inputs.shape)[1:]))
        if expected != list(x.shape)[1:]:
            raise ValueError(f"Size mismatch: expected {expected}, got {list(x.shape)[1:]}")
        return x


class ResNet18Conv(ConvBase):
    """torchvision's resnet18 without its avgpool and fc: [B, 3, H, W] -> [B, 512, ceil(H/32), ceil(W/32)]."""

    def __init__(self, input_channel=3, pretrained=False, input_coord_conv=False):
        super().__init__()
        assert input_channel == 3 and not pretrained and not input_coord_conv, "PLEX's configuration"
        net = vision_models.resnet18(weights=None)
        self.nets = nn.Sequential(*(list(net.children())[:-2]))

    def output_shape(self, input_shape):
        return [512, int(math.ceil(input_shape[1] / 32.0)), int(math.ceil(input_shape[2] / 32.0))]


class SpatialSoftmax(ConvBase):
    """1x1 conv to num_kp maps, softmax over each map's pixels (divided by the temperature), expected
    (x, y) in [-1, 1] per map -> [B, num_kp, 2]. In training mode, adds noise_std * N(0, 1) to the
    keypoints (PLEX's noise_std is 0, which robomimic still computes)."""

    def __init__(self, input_shape, num_kp=None, temperature=1.0, learnable_temperature=False,
                 output_variance=False, noise_std=0.0):
        super().__init__()
        assert not output_variance, "PLEX's configuration"
        self._in_c, self._in_h, self._in_w = input_shape
        if num_kp is not None:
            self.nets = nn.Conv2d(self._in_c, num_kp, kernel_size=1)
            self._num_kp = num_kp
        else:
            self.nets = None
            self._num_kp = self._in_c
        self.noise_std = noise_std
        if learnable_temperature:
            self.register_parameter("temperature", nn.Parameter(torch.ones(1) * temperature))
        else:
            self.register_buffer("temperature", torch.ones(1) * temperature)
        pos_x, pos_y = np.meshgrid(np.linspace(-1.0, 1.0, self._in_w), np.linspace(-1.0, 1.0, self._in_h))
        self.register_buffer("pos_x", torch.from_numpy(pos_x.reshape(1, -1)).float())
        self.register_buffer("pos_y", torch.from_numpy(pos_y.reshape(1, -1)).float())

    def output_shape(self, input_shape):
        return [self._num_kp, 2]

    def forward(self, feature):
        assert list(feature.shape[1:]) == [self._in_c, self._in_h, self._in_w]
        if self.nets is not None:
            feature = self.nets(feature)
        attention = F.softmax(feature.reshape(-1, self._in_h * self._in_w) / self.temperature, dim=-1)
        expected_x = torch.sum(self.pos_x * attention, dim=1, keepdim=True)
        expected_y = torch.sum(self.pos_y * attention, dim=1, keepdim=True)
        keypoints = torch.cat([expected_x, expected_y], 1).view(-1, self._num_kp, 2)
        if self.training:
            keypoints += torch.randn_like(keypoints) * self.noise_std
        return keypoints


class SpatialMeanPool(Module):
    """Imported by PLEX for an isinstance check on a tune style the paper does not use."""

    def __init__(self, *_args, **_kwargs):
        raise NotImplementedError("SpatialMeanPool is not on PLEX's Meta-World code path")


class VisualCore(ConvBase):
    def __init__(self, input_shape, backbone_class, backbone_kwargs, pool_class=None, pool_kwargs=None,
                 flatten=True, feature_dimension=None):
        super().__init__()
        self.input_shape = input_shape
        backbone_kwargs = dict(backbone_kwargs, input_channel=input_shape[0])
        backbone_cls = _CLASSES[backbone_class]
        self.backbone = backbone_cls(**extract_class_init_kwargs_from_dict(backbone_cls, backbone_kwargs, copy=True))
        feat_shape = self.backbone.output_shape(input_shape)
        net_list = [self.backbone]
        self.pool = None
        if pool_class is not None:
            pool_cls = _CLASSES[pool_class]
            pool_kwargs = dict(pool_kwargs or {}, input_shape=feat_shape)
            self.pool = pool_cls(**extract_class_init_kwargs_from_dict(pool_cls, pool_kwargs, copy=True))
            feat_shape = self.pool.output_shape(feat_shape)
            net_list.append(self.pool)
        if flatten:
            net_list.append(nn.Flatten(start_dim=1, end_dim=-1))
        self.feature_dimension = feature_dimension
        self.flatten = flatten
        if feature_dimension is not None:
            assert flatten
            net_list.append(nn.Linear(int(np.prod(feat_shape)), feature_dimension))
        self.nets = nn.Sequential(*net_list)

    def output_shape(self, input_shape):
        if self.feature_dimension is not None:
            return [self.feature_dimension]
        feat_shape = self.backbone.output_shape(input_shape)
        if self.pool is not None:
            feat_shape = self.pool.output_shape(feat_shape)
        return [int(np.prod(feat_shape))] if self.flatten else feat_shape

    def forward(self, inputs):
        assert tuple(inputs.shape)[-len(self.input_shape):] == tuple(self.input_shape)
        return super().forward(inputs)


class Randomizer(Module):
    pass


class CropRandomizer(Randomizer):
    """Random crop_height x crop_width crops on the way in, the mean over the num_crops crops' features
    on the way out. This robomimic version crops randomly in eval mode too (no center crop)."""

    def __init__(self, input_shape, crop_height, crop_width, num_crops=1, pos_enc=False):
        super().__init__()
        assert len(input_shape) == 3 and crop_height < input_shape[1] and crop_width < input_shape[2]
        self.input_shape = input_shape
        self.crop_height = crop_height
        self.crop_width = crop_width
        self.num_crops = num_crops
        self.pos_enc = pos_enc

    def output_shape_in(self, input_shape=None):
        return [self.input_shape[0] + (2 if self.pos_enc else 0), self.crop_height, self.crop_width]

    def forward_in(self, inputs):
        crops, _ = ObsUtils.sample_random_image_crops(inputs, self.crop_height, self.crop_width,
                                                      self.num_crops, self.pos_enc)
        return crops.reshape(-1, *crops.shape[2:])  # [B, N, ...] -> [B * N, ...]

    def forward_out(self, inputs):
        return inputs.reshape(inputs.shape[0] // self.num_crops, self.num_crops, *inputs.shape[1:]).mean(dim=1)


_CLASSES = {c.__name__: c for c in (ResNet18Conv, SpatialSoftmax)}
ObsUtils.OBS_ENCODER_CORES["VisualCore"] = VisualCore
ObsUtils.OBS_RANDOMIZERS["CropRandomizer"] = CropRandomizer
