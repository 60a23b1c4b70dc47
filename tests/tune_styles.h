// The executor tune styles of a one-network baseline (MLP-BC, BC-RNN), checked the same way for
// each: last_block trains the body's last layer and the action head, linear_probe only the head's
// output layer, none nothing, all everything, and an unknown style is a UserError.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "plex/core/error.h"
#include "plex/models/policy.h"

namespace plex::testing {

// `first` / `last`: parameter names of the body's first and last layer. The head must have one
// hidden layer (action_head.mlp.0) before its output (action_head.out).
inline void ExpectExecutorTuneStyles(models::PolicyImpl& m, const std::vector<std::string>& first,
                                     const std::vector<std::string>& last) {
  auto trainable = [&](const std::string& name) { return m.named_parameters()[name].requires_grad(); };
  models::TuneConfig t;
  t.executor = "last_block";
  m.ApplyTune(t);
  for (const auto& p : first) EXPECT_FALSE(trainable(p)) << "last_block: " << p;
  for (const auto& p : last) EXPECT_TRUE(trainable(p)) << "last_block: " << p;
  EXPECT_TRUE(trainable("action_head.mlp.0.weight"));
  EXPECT_TRUE(trainable("action_head.out.weight"));
  t.executor = "linear_probe";
  m.ApplyTune(t);
  for (const auto& p : last) EXPECT_FALSE(trainable(p)) << "linear_probe: " << p;
  EXPECT_TRUE(trainable("action_head.out.weight"));
  t.executor = "none";
  m.ApplyTune(t);
  EXPECT_FALSE(trainable("action_head.out.weight"));
  t.executor = "all";
  m.ApplyTune(t);
  for (const auto& p : first) EXPECT_TRUE(trainable(p)) << "all: " << p;
  t.executor = "most";
  EXPECT_THROW(m.ApplyTune(t), plex::UserError);
}

}  // namespace plex::testing
