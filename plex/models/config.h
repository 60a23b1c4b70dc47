// Configs of every model component (no torch here: the CLI and experiment files read them
// without pulling in LibTorch). Each field's rule is declared beside it in Serialize; Check()
// holds what spans fields; Validate() runs both (plex/core/config.h's ConfigChecker) and
// names the full key path of what it rejects.
#pragma once

#include <string>
#include <vector>

#include "plex/core/config.h"

namespace plex::models {

// Per-camera image encoder (robomimic VisualCore layout): crop -> conv trunk -> spatial
// softmax -> Linear(2*keypoints, feature_dim) -> ReLU.
struct ImageEncoderConfig {
  std::vector<std::string> cameras{"corner"};  // feature order = this order
  int image_size = 84;                         // input H = W
  int crop_size = 76;                          // random crop at train time, centre crop in eval
  std::string trunk = "resnet18";              // resnet18 | light | torchscript
  int light_channels = 32;                     // light trunk width
  int keypoints = 32;                          // spatial-softmax keypoints
  int feature_dim = 64;                        // per-camera output
  std::string torchscript_path;                // trunk = torchscript: [N,3,h,w] float in [0,1] -> [N,D]
  int torchscript_dim = 0;                     // D; 0 = probe the module once at load

  template <class A>
  void Serialize(A* a) {
    a->Visit("cameras", &cameras, Required());
    a->Visit("image_size", &image_size, AtLeast(8));
    a->Visit("crop_size", &crop_size, AtLeast(1));  // and <= image_size (Check)
    a->Visit("trunk", &trunk, {"resnet18", "light", "torchscript"});
    a->Visit("light_channels", &light_channels, AtLeast(1));
    a->Visit("keypoints", &keypoints, AtLeast(1));
    a->Visit("feature_dim", &feature_dim, AtLeast(1));
    a->Visit("torchscript_path", &torchscript_path,
             CheckedIf(trunk == "torchscript", "trunk = torchscript") & Required());
    a->Visit("torchscript_dim", &torchscript_dim);
  }
  void Check(ConfigChecker* c) const;
  // `where` names the caller in errors; keys are named as in a run config (model.obs.image.*)
  void Validate(const std::string& where) const;
};

// What turns one time step's observation into the per-step feature vector that
// image_combiner maps to the hidden size.
struct ObsEncoderConfig {
  std::string kind = "image";               // image | lowdim
  ImageEncoderConfig image;                 // kind = image
  int lowdim_dim = 0;                       // kind = lowdim: state vector size
  std::string lowdim_encoder = "identity";  // identity | mlp (kind = lowdim)
  std::vector<int> lowdim_hidden{};         // mlp hidden sizes; output size = last entry

  template <class A>
  void Serialize(A* a) {
    a->Visit("kind", &kind, {"image", "lowdim"});
    a->Visit("image", &image, CheckedIf(kind == "image"));
    a->Visit("lowdim_dim", &lowdim_dim, CheckedIf(kind == "lowdim", "kind = lowdim") & AtLeast(1));
    a->Visit("lowdim_encoder", &lowdim_encoder, {"identity", "mlp"});
    a->Visit("lowdim_hidden", &lowdim_hidden,
             CheckedIf(kind == "lowdim" && lowdim_encoder == "mlp", "lowdim_encoder = mlp") & Required());
  }
  // keys are named as in a run config (model.obs.*)
  void Validate(const std::string& where) const;
};

// GPT-2 transformer with a pluggable positional encoding.
struct TransformerConfig {
  int layers = 3;
  int heads = 4;                      // divides the model's hidden (ModelConfig::Check)
  int context = 30;                   // K, time steps in the window
  std::string position = "relative";  // relative | absolute | global (relative: even hidden)
  int max_timestep = 2000;            // global: episode timesteps must be < this
  double resid_dropout = 0.2;
  double attn_dropout = 0.2;
  double embd_dropout = 0.1;  // the reference keeps GPT2Config's 0.1 here

  template <class A>
  void Serialize(A* a) {
    a->Visit("layers", &layers, AtLeast(1));
    a->Visit("heads", &heads, AtLeast(1));
    a->Visit("context", &context, AtLeast(1));
    a->Visit("position", &position, {"relative", "absolute", "global"});
    a->Visit("max_timestep", &max_timestep, AtLeast(1));
    a->Visit("resid_dropout", &resid_dropout, AtLeast(0) & Below(1));
    a->Visit("attn_dropout", &attn_dropout, AtLeast(0) & Below(1));
    a->Visit("embd_dropout", &embd_dropout, AtLeast(0) & Below(1));
  }
};

struct ActionHeadConfig {
  std::string kind = "deterministic";  // deterministic | gaussian | gmm
  int hidden_layers = 1;               // Linear(h,h)+ReLU layers before the output (PLEX 1, DT 0)
  int modes = 5;                       // gmm
  double min_std = 1e-4;               // gaussian / gmm
  template <class A>
  void Serialize(A* a) {
    a->Visit("kind", &kind, {"deterministic", "gaussian", "gmm"});
    a->Visit("hidden_layers", &hidden_layers, AtLeast(0));
    a->Visit("modes", &modes, AtLeast(1));
    a->Visit("min_std", &min_std, Above(0));
  }
};

// bc_rnn: the recurrent core of Robomimic's BC-RNN (its algo.rnn defaults).
struct RnnConfig {
  int layers = 2;     // LSTM layers
  int hidden = 1000;  // LSTM hidden size
  int horizon = 10;   // steps per LSTM run from a zero state (Robomimic's seq_length and
                      // rollout reset period); must equal planner.context, the window length
                      // the trainer and the deploy policy use for every non-PLEX model
  template <class A>
  void Serialize(A* a) {
    a->Visit("layers", &layers, AtLeast(1));
    a->Visit("hidden", &hidden, AtLeast(1));
    a->Visit("horizon", &horizon, AtLeast(1));
  }
};

// Which parameters train (see plex/models/freezing.h).
struct TuneConfig {
  std::string image_encoder = "all";  // all | fc | none
  std::string embeddings = "all";     // all | none (combiners, low-dim encoders, placeholders)
  std::string planner = "all";        // all | last_block | linear_probe | none
  std::string executor = "all";       // all | last_block | linear_probe | none
  // The action head and the missing-modality placeholders (missing_proprio / _action /
  // _return) train in every stage, whatever the styles above say, as in the authors' code
  // (their trajectory model marks predict_action and every missing_* embedding trainable on
  // top of the stage's styles). false: only what the styles name (plex-cpp's earlier rule).
  bool reference_always_trainable = true;
  template <class A>
  void Serialize(A* a) {
    a->Visit("image_encoder", &image_encoder, {"all", "fc", "none"});
    a->Visit("embeddings", &embeddings, {"all", "none"});
    a->Visit("planner", &planner, {"all", "last_block", "linear_probe", "none"});
    a->Visit("executor", &executor, {"all", "last_block", "linear_probe", "none"});
    a->Visit("reference_always_trainable", &reference_always_trainable);
  }
};

struct ModelConfig {
  std::string kind = "plex";  // plex | dt | mlp_bc | bc_rnn (see plex/models/registry.h)
  int hidden = 256;
  ObsEncoderConfig obs;
  int proprio_dim = 8;  // 0 = no proprio
  int action_dim = 4;
  std::vector<std::string> masked{"proprio", "action"};  // subset of proprio, action
  bool condition_on_returns = false;                     // false = BC mode: return tokens are a placeholder
  int lookahead = 1;                                     // L (plex)
  TransformerConfig planner;                             // plex: planner; dt: the transformer
  TransformerConfig executor;
  bool pos_on_predicted = true;  // absolute PE also on predicted-path executor input
                                 // (the reference drops it: a bug; false reproduces it)
  ActionHeadConfig action_head;
  std::vector<int> mlp_hidden{256, 256};  // mlp_bc
  RnnConfig rnn;                          // bc_rnn
  TuneConfig tune;
  uint64_t seed = 0;  // parameter init and crop randomness

  template <class A>
  void Serialize(A* a) {
    a->Visit("kind", &kind, {"plex", "dt", "mlp_bc", "bc_rnn"});
    a->Visit("hidden", &hidden, AtLeast(2));
    a->Visit("obs", &obs);
    a->Visit("proprio_dim", &proprio_dim, AtLeast(0));
    a->Visit("action_dim", &action_dim, AtLeast(1));
    a->Visit("masked", &masked, OneOf({"proprio", "action"}));
    a->Visit("condition_on_returns", &condition_on_returns);
    a->Visit("lookahead", &lookahead, AtLeast(1));
    a->Visit("planner", &planner);
    a->Visit("executor", &executor, CheckedIf(kind == "plex"));
    a->Visit("pos_on_predicted", &pos_on_predicted);
    a->Visit("action_head", &action_head);
    a->Visit("mlp_hidden", &mlp_hidden, CheckedIf(kind == "mlp_bc", "kind = mlp_bc") & Required());
    a->Visit("rnn", &rnn, CheckedIf(kind == "bc_rnn"));
    a->Visit("tune", &tune);
    a->Visit("seed", &seed);
  }
  void Check(ConfigChecker* c) const;
  // A model config as it sits in a run config: keys are named model.*.
  void Validate(const std::string& where) const;
  bool IsMasked(const std::string& modality) const;
};

// Reads the `model:` section of a YAML file (or the whole file if it has no such key) and
// validates it; errors name the keys as the file spells them (model.planner.layers, or
// planner.layers in a file that is the model config alone).
ModelConfig LoadModelConfig(const std::string& file);

}  // namespace plex::models
