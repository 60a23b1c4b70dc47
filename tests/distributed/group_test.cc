// The launch variables (torchrun's, SLURM's) and the c10d group in one process: two ranks on
// two threads over loopback (Gloo), bucketed all-reduce and broadcast, a rank that never joins.
#include <gtest/gtest.h>

#include <cstdlib>
#include <future>
#include <string>
#include <vector>

#include "plex/distributed/group.h"
#include "plex/distributed/launch.h"
#include "tests/error_of.h"

namespace plex::distributed {
namespace {

using plex::testing::ErrorOf;

// Sets variables for one test and restores a clean environment after it.
class Env {
 public:
  Env(std::initializer_list<std::pair<const char*, const char*>> vars) {
    Clear();
    for (const auto& [k, v] : vars) setenv(k, v, 1);
  }
  ~Env() { Clear(); }

 private:
  static void Clear() {
    for (const char* k : {"RANK", "WORLD_SIZE", "LOCAL_RANK", "MASTER_ADDR", "MASTER_PORT",
                          "TORCHELASTIC_USE_AGENT_STORE", "SLURM_PROCID", "SLURM_NTASKS", "SLURM_LOCALID"})
      unsetenv(k);
  }
};

TEST(Launch, TorchrunThenSlurmThenOneProcess) {
  {
    Env e{};
    const auto l = LaunchFromEnvironment();
    EXPECT_EQ(l.world_size, 1);
    EXPECT_EQ(l.source, "none");
  }
  {
    Env e{{"RANK", "3"},
          {"WORLD_SIZE", "4"},
          {"LOCAL_RANK", "1"},
          {"MASTER_ADDR", "node0"},
          {"MASTER_PORT", "29511"},
          {"TORCHELASTIC_USE_AGENT_STORE", "True"},
          {"SLURM_PROCID", "0"},
          {"SLURM_NTASKS", "2"}};
    const auto l = LaunchFromEnvironment();
    EXPECT_EQ(l.source, "torchrun");  // torchrun's variables win over SLURM's
    EXPECT_EQ(l.rank, 3);
    EXPECT_EQ(l.world_size, 4);
    EXPECT_EQ(l.local_rank, 1);
    EXPECT_EQ(l.master_addr, "node0");
    EXPECT_EQ(l.master_port, 29511);
    EXPECT_TRUE(l.agent_store);
  }
  {
    Env e{{"SLURM_PROCID", "5"}, {"SLURM_NTASKS", "8"}, {"SLURM_LOCALID", "1"}, {"MASTER_ADDR", "n1"}};
    const auto l = LaunchFromEnvironment();
    EXPECT_EQ(l.source, "slurm");
    EXPECT_EQ(l.rank, 5);
    EXPECT_EQ(l.world_size, 8);
    EXPECT_EQ(l.local_rank, 1);
    EXPECT_EQ(l.master_port, 29500);
    EXPECT_FALSE(l.agent_store);
  }
}

TEST(Launch, BadVariablesAreNamed) {
  const std::vector<std::pair<std::vector<std::pair<const char*, const char*>>, std::string>> cases{
      {{{"RANK", "x"}, {"WORLD_SIZE", "2"}}, "environment variable RANK='x': expected a whole number in [0, 1]"},
      {{{"RANK", "2"}, {"WORLD_SIZE", "2"}}, "RANK='2': expected a whole number in [0, 1]"},
      {{{"RANK", "0"}}, "RANK is set but WORLD_SIZE is not"},
      {{{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "70000"}}, "MASTER_PORT='70000'"},
      {{{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}, "SLURM_NTASKS=2 but MASTER_ADDR is not set"},
  };
  for (const auto& [vars, expected] : cases) {
    Env e{};
    for (const auto& [k, v] : vars) setenv(k, v, 1);
    const std::string msg = ErrorOf([] { LaunchFromEnvironment(); });
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
  }
}

Launch Loopback(int rank, int world, int port) {
  Launch l;
  l.rank = rank;
  l.local_rank = rank;
  l.world_size = world;
  l.master_port = port;
  l.source = "test";
  return l;
}

// Rank r holds tensors of value r + 1 in several dtypes and shapes; with 64-byte buckets every
// few tensors make a bucket of their own.
TEST(Group, BucketedAllReduceAndBroadcastOverTwoRanks) {
  DistributedConfig cfg;
  cfg.timeout_s = 30;
  cfg.bucket_mb = 64.0 / (1024 * 1024);
  const int port = FreeLocalPort();
  auto rank = [&](int r) {
    Group g(Loopback(r, 2, port), cfg, "cpu");
    EXPECT_EQ(g.backend(), "gloo");
    std::vector<torch::Tensor> t{torch::full({3, 5}, r + 1.0), torch::full({7}, r + 1.0),
                                 torch::full({2}, r + 1.0, torch::kFloat64), torch::full({40}, r + 1.0),
                                 torch::full({4, 2}, r + 1.0).t()};  // a non-contiguous one
    g.AllReduceSum(t);
    for (const auto& x : t) EXPECT_TRUE(torch::all(x == 3.0).item<bool>()) << x;
    EXPECT_EQ(g.reduced_bytes(), (15 + 7 + 40 + 8) * 4 + 2 * 8);
    std::vector<torch::Tensor> b{torch::full({6}, 10.0 * (r + 1)), torch::full({2, 2}, -1.0 * (r + 1))};
    g.Broadcast(b, 1);
    EXPECT_TRUE(torch::all(b[0] == 20.0).item<bool>());
    EXPECT_TRUE(torch::all(b[1] == -2.0).item<bool>());
    g.Barrier();
  };
  auto other = std::async(std::launch::async, rank, 1);
  rank(0);
  other.get();
}

// ... and NCCL without a CUDA LibTorch is refused on every rank, after they joined.
TEST(Group, ARankThatNeverJoinsIsNamedWithinTheTimeout) {
  DistributedConfig cfg;
  cfg.timeout_s = 1;
  const std::string msg = ErrorOf([&] { Group g(Loopback(0, 3, FreeLocalPort()), cfg, "cpu"); });
  EXPECT_NE(msg.find("rank 0 of 3: ranks 1, 2 of 3 did not join within 1 s"), std::string::npos) << msg;
  cfg.backend = "nccl";
  const int port = FreeLocalPort();
  auto peer =
      std::async(std::launch::async, [&] { return ErrorOf([&] { Group g(Loopback(1, 2, port), cfg, "cpu"); }); });
  const std::string nccl = ErrorOf([&] { Group g(Loopback(0, 2, port), cfg, "cpu"); });
  peer.get();
  if (!HasNccl()) {
    EXPECT_NE(nccl.find("nccl needs a CUDA LibTorch"), std::string::npos) << nccl;
  }
}

}  // namespace
}  // namespace plex::distributed
