"""Conv1D and the PreTrainedModel base that PLEX's GPT2Model builds on. Head pruning and
SequenceSummary are imported by trajectory_gpt2 but never reached by PLEX (no pruned heads, no
summary head), so they fail loudly instead of pretending."""
import torch
from torch import nn


class Conv1D(nn.Module):
    """GPT-2's linear layer with the weight stored transposed, [in, out]; y = x @ W + b via addmm."""

    def __init__(self, nf, nx):
        super().__init__()
        self.nf = nf
        self.weight = nn.Parameter(torch.empty(nx, nf))
        self.bias = nn.Parameter(torch.zeros(nf))
        nn.init.normal_(self.weight, std=0.02)

    def forward(self, x):
        size_out = x.size()[:-1] + (self.nf,)
        x = torch.addmm(self.bias, x.view(-1, x.size(-1)), self.weight)
        return x.view(size_out)


class PreTrainedModel(nn.Module):
    def __init__(self, config, *inputs, **kwargs):
        super().__init__()
        self.config = config

    @property
    def dtype(self):
        return next(p.dtype for p in self.parameters() if p.is_floating_point())

    def init_weights(self):
        # transformers: prune configured heads (PLEX configures none), apply _init_weights to every
        # submodule, tie input/output embeddings (GPT2Model has no output embeddings).
        if self.config.pruned_heads:
            raise NotImplementedError("head pruning")
        self.apply(self._init_weights)

    def get_head_mask(self, head_mask, num_hidden_layers):
        if head_mask is not None:
            raise NotImplementedError("head masks")
        return [None] * num_hidden_layers


def _unused(name):
    def fail(*_args, **_kwargs):
        raise NotImplementedError(f"{name} is not on PLEX's code path and is not stood in for")
    return fail


class SequenceSummary(nn.Module):
    def __init__(self, *_args, **_kwargs):
        _unused("SequenceSummary")()


find_pruneable_heads_and_indices = _unused("find_pruneable_heads_and_indices")
prune_conv1d_layer = _unused("prune_conv1d_layer")
