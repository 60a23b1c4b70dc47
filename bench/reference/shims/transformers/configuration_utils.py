"""PretrainedConfig: a bag of attributes with the defaults trajectory_gpt2 reads."""


class PretrainedConfig:
    def __init__(self, return_dict=True, output_hidden_states=False, output_attentions=False,
                 torchscript=False, pruned_heads=None, add_cross_attention=False, **kwargs):
        self.return_dict = return_dict
        self.output_hidden_states = output_hidden_states
        self.output_attentions = output_attentions
        self.torchscript = torchscript
        self.pruned_heads = dict(pruned_heads or {})
        self.add_cross_attention = add_cross_attention
        # Like transformers, keep unknown keyword arguments as attributes: PLEX passes n_ctx, K and
        # relative_position_encodings this way.
        for key, value in kwargs.items():
            setattr(self, key, value)

    @property
    def use_return_dict(self):
        return self.return_dict and not self.torchscript
