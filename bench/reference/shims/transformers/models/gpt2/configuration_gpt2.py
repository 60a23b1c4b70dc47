"""GPT2Config with transformers 4.30's defaults for the fields GPT-2 models read (the summary-head and
token-id fields that only other heads read are left out). PLEX sets n_layer, n_head, n_embd,
n_positions, activation_function ('relu'), resid_pdrop and attn_pdrop; the rest come from here and
shape the computation: embd_pdrop 0.1, layer_norm_epsilon 1e-5, initializer_range 0.02, n_inner None
(4 * n_embd), use_cache True."""
from transformers.configuration_utils import PretrainedConfig


class GPT2Config(PretrainedConfig):
    def __init__(self, vocab_size=50257, n_positions=1024, n_embd=768, n_layer=12, n_head=12,
                 n_inner=None, activation_function="gelu_new", resid_pdrop=0.1, embd_pdrop=0.1,
                 attn_pdrop=0.1, layer_norm_epsilon=1e-5, initializer_range=0.02, use_cache=True, **kwargs):
        self.vocab_size = vocab_size
        self.n_positions = n_positions
        self.n_embd = n_embd
        self.n_layer = n_layer
        self.n_head = n_head
        self.n_inner = n_inner
        self.activation_function = activation_function
        self.resid_pdrop = resid_pdrop
        self.embd_pdrop = embd_pdrop
        self.attn_pdrop = attn_pdrop
        self.layer_norm_epsilon = layer_norm_epsilon
        self.initializer_range = initializer_range
        self.use_cache = use_cache
        super().__init__(**kwargs)
