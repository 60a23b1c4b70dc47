// Access to tests/data/golden (tensors written by the authors' Python code; PROVENANCE.md) for
// parity tests.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <string>

namespace plex::testing {

using TensorMap = std::map<std::string, torch::Tensor>;

// Loads one golden file (a torch.save'd dict[str, Tensor]); fails the test if absent.
const TensorMap& Golden(const std::string& name);

// Entries under `prefix/` with the prefix stripped (e.g. "state_dict").
TensorMap WithPrefix(const TensorMap& all, const std::string& prefix);

// max |a - b| <= atol + rtol * |b| elementwise, with the worst offender in the message.
::testing::AssertionResult AllClose(const torch::Tensor& a, const torch::Tensor& b, double atol, double rtol = 0.0);

}  // namespace plex::testing
