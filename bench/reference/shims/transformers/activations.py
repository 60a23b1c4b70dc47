"""ACT2FN: activation name -> a fresh module instance, as transformers' ClassInstantier does."""
import math

import torch
from torch import nn


class NewGELUActivation(nn.Module):
    """GPT-2's tanh approximation of GELU ('gelu_new', GPT2Config's default activation)."""

    def forward(self, x):
        return 0.5 * x * (1.0 + torch.tanh(math.sqrt(2.0 / math.pi) * (x + 0.044715 * torch.pow(x, 3.0))))


class _Instantiator(dict):
    def __getitem__(self, name):
        return super().__getitem__(name)()


ACT2FN = _Instantiator({"relu": nn.ReLU, "gelu_new": NewGELUActivation})
