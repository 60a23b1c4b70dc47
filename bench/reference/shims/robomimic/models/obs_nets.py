"""ObservationEncoder: per observation key, randomizer.forward_in -> core net -> activation (ReLU) ->
randomizer.forward_out -> flatten, then the keys' features concatenated."""
from collections import OrderedDict
from copy import deepcopy

import torch
from torch import nn

import robomimic.utils.obs_utils as ObsUtils
from robomimic.models.base_nets import Module, Randomizer
from robomimic.utils.python_utils import extract_class_init_kwargs_from_dict


def obs_encoder_factory(obs_shapes, feature_activation=nn.ReLU, encoder_kwargs=None):
    assert encoder_kwargs is not None, "PLEX always passes encoder_kwargs"
    enc = ObservationEncoder(feature_activation=feature_activation)
    for key, obs_shape in obs_shapes.items():
        kwargs = deepcopy(encoder_kwargs[ObsUtils.OBS_KEYS_TO_MODALITIES[key]])
        for part, registry in (("core", ObsUtils.OBS_ENCODER_CORES), ("obs_randomizer", ObsUtils.OBS_RANDOMIZERS)):
            part_kwargs = kwargs.get(f"{part}_kwargs") or {}
            part_kwargs["input_shape"] = obs_shape
            if kwargs[f"{part}_class"] is not None:
                part_kwargs = extract_class_init_kwargs_from_dict(registry[kwargs[f"{part}_class"]], part_kwargs)
            kwargs[f"{part}_kwargs"] = part_kwargs
        randomizer = None
        if kwargs["obs_randomizer_class"] is not None:
            randomizer = ObsUtils.OBS_RANDOMIZERS[kwargs["obs_randomizer_class"]](**kwargs["obs_randomizer_kwargs"])
        enc.register_obs_key(key, obs_shape, kwargs["core_class"], kwargs["core_kwargs"], randomizer)
    enc.make()
    return enc


class ObservationEncoder(Module):
    def __init__(self, feature_activation=nn.ReLU):
        super().__init__()
        self.obs_shapes = OrderedDict()
        self.obs_nets_classes = OrderedDict()
        self.obs_nets_kwargs = OrderedDict()
        self.obs_nets = nn.ModuleDict()
        self.obs_randomizers = nn.ModuleDict()
        self.feature_activation = feature_activation
        self._locked = False

    def register_obs_key(self, name, shape, net_class, net_kwargs, randomizer=None):
        assert not self._locked and name not in self.obs_shapes
        net_kwargs = deepcopy(net_kwargs) if net_kwargs is not None else {}
        if randomizer is not None:
            assert isinstance(randomizer, Randomizer)
            # the core sees the randomizer's output (the 76x76 crop), not the raw image
            net_kwargs["input_shape"] = randomizer.output_shape_in(shape)
        self.obs_shapes[name] = shape
        self.obs_nets_classes[name] = net_class
        self.obs_nets_kwargs[name] = net_kwargs
        self.obs_nets[name] = None
        self.obs_randomizers[name] = randomizer

    def make(self):
        assert not self._locked
        for key in self.obs_shapes:
            if self.obs_nets_classes[key] is not None:
                self.obs_nets[key] = ObsUtils.OBS_ENCODER_CORES[self.obs_nets_classes[key]](**self.obs_nets_kwargs[key])
        self.activation = self.feature_activation() if self.feature_activation is not None else None
        self._locked = True

    def forward(self, obs_dict):
        assert self._locked and set(self.obs_shapes).issubset(obs_dict)
        feats = []
        for key in self.obs_shapes:
            x = obs_dict[key]
            if self.obs_randomizers[key] is not None:
                x = self.obs_randomizers[key].forward_in(x)
            if self.obs_nets[key] is not None:
                x = self.obs_nets[key](x)
                if self.activation is not None:
                    x = self.activation(x)
            if self.obs_randomizers[key] is not None:
                x = self.obs_randomizers[key].forward_out(x)
            feats.append(x.reshape(x.shape[0], -1))
        return torch.cat(feats, dim=-1)
