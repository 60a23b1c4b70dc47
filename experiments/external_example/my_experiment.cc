// An experiment file written against the installed library: build a model from a YAML
// config, freeze it the paper's way, and take one optimiser step on a synthetic batch.
#include <plex/models/freezing.h>
#include <plex/models/registry.h>
#include <plex/models/synthetic.h>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: my_experiment MODEL.yaml\n";
    return 2;
  }
  auto config = plex::models::LoadModelConfig(argv[1]);
  config.tune.planner = "last_block";  // finetune the planner's last block only
  config.tune.executor = config.tune.embeddings = config.tune.image_encoder = "none";
  auto policy = plex::models::MakePolicy(config);
  auto params = plex::models::TrainableParameters(*policy);
  torch::optim::AdamW opt(params, torch::optim::AdamWOptions(5e-4).weight_decay(1e-5));
  auto batch = plex::models::SyntheticBatch(config, 2, 0);
  auto out = policy->Forward(batch, plex::models::LossWeights{0, 1, 1, 0});
  out.losses.at("total").backward();
  opt.step();
  std::cout << plex::models::FormatParamReport(plex::models::ReportParameters(*policy));
  std::cout << "one finetuning step, loss " << out.losses.at("total").item<double>() << "\n";
  return 0;
}
