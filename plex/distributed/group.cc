// c10d's own pieces do the work (TCPStore, PrefixStore, ProcessGroupGloo / ProcessGroupNCCL);
// this file adds the joining, bucketing and fault naming that a trainer needs around them.
// ProcessGroupGloo.hpp declares the class only under USE_C10D_GLOO (LibTorch's build sets it
// for its own sources; the Debian LibTorch is built with Gloo).
#define USE_C10D_GLOO 1
#ifdef PLEX_WITH_NCCL
#define USE_C10D_NCCL 1
#endif

#include "plex/distributed/group.h"

#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef PLEX_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <thread>

namespace plex::distributed {

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string Text(const std::exception& e) {
  if (const auto* c = dynamic_cast<const c10::Error*>(&e)) return c->what_without_backtrace();
  return e.what();
}

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::string RankList(const std::vector<int>& ranks) {
  std::string s = ranks.size() == 1 ? "rank " : "ranks ";
  for (size_t i = 0; i < ranks.size(); ++i) s += (i ? ", " : "") + std::to_string(ranks[i]);
  return s;
}

std::string Seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g s", s);
  return b;
}

}  // namespace

struct Group::Impl {
  Launch launch;
  DistributedConfig config;
  std::string backend;
  std::string where;                      // "MASTER_ADDR:MASTER_PORT"
  c10::intrusive_ptr<c10d::Store> store;  // prefixed: plex/<restart>/
  c10::intrusive_ptr<c10d::ProcessGroup> pg;
  torch::Device device{torch::kCPU};  // where SumValues' buffer lives
  int64_t bytes = 0;
  double seconds = 0;

  std::thread heartbeat;
  std::mutex mu;
  std::condition_variable cv;
  bool stop = false;

  // also when the constructor throws (a rank that never joined): the heartbeat thread ends here
  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    cv.notify_all();
    if (heartbeat.joinable()) heartbeat.join();
  }

  milliseconds timeout() const { return milliseconds(static_cast<int64_t>(config.timeout_s * 1000)); }
  std::string Me() const { return "rank " + std::to_string(launch.rank) + " of " + std::to_string(launch.world_size); }

  void Connect();
  void Join();
  void MakeProcessGroup(const std::string& device);
  void StartHeartbeat();
  // Why a collective failed, in terms of ranks ("" when nothing names one).
  std::string Diagnose();
  [[noreturn]] void Fail(const std::string& what, const std::exception& e);
  void Run(const std::string& what, const std::vector<torch::Tensor>& tensors, bool broadcast, int root);
};

void Group::Impl::Connect() {
  c10d::TCPStoreOptions o;
  o.port = static_cast<uint16_t>(launch.master_port);
  o.isServer = launch.rank == 0 && !launch.agent_store;
  o.waitWorkers = false;
  o.timeout = timeout();
  where = launch.master_addr + ":" + std::to_string(launch.master_port);
  c10::intrusive_ptr<c10d::TCPStore> tcp;
  try {
    tcp = c10::make_intrusive<c10d::TCPStore>(launch.master_addr, o);
  } catch (const std::exception& e) {
    if (o.isServer)
      throw DistributedError(Me() + ": cannot host the rendezvous store on port " + std::to_string(launch.master_port) +
                             " (MASTER_PORT): " + Text(e));
    throw DistributedError(Me() + ": cannot reach the rendezvous store at " + where +
                           " (MASTER_ADDR:MASTER_PORT) within " + Seconds(config.timeout_s) + ": is rank 0 running? " +
                           Text(e));
  }
  const char* restart = std::getenv("TORCHELASTIC_RESTART_COUNT");
  store = c10::make_intrusive<c10d::PrefixStore>("plex/" + std::string(restart ? restart : "0"), tcp);
}

// Every rank announces itself, then waits until all have: a rank that never comes is named.
void Group::Impl::Join() {
  // the store can go away meanwhile: rank 0, which hosts it, failed before the others joined
  auto check = [&](const std::function<bool()>& op) {
    try {
      return op();
    } catch (const std::exception& e) {
      throw DistributedError(Me() + ": lost the rendezvous store at " + where + " while joining" +
                             (launch.agent_store ? "" : " (rank 0, which hosts it, stopped?)") + ": " + Text(e));
    }
  };
  check([&] {
    store->set("join/" + std::to_string(launch.rank), Bytes("1"));
    return true;
  });
  const auto deadline = Clock::now() + timeout();
  for (;;) {
    std::vector<int> missing;
    for (int r = 0; r < launch.world_size; ++r)
      if (!check([&] { return store->check({"join/" + std::to_string(r)}); })) missing.push_back(r);
    if (missing.empty()) return;
    if (Clock::now() >= deadline)
      throw DistributedError(Me() + ": " + RankList(missing) + " of " + std::to_string(launch.world_size) +
                             " did not join within " + Seconds(config.timeout_s) +
                             " (train.distributed.timeout_s; store " + where + ")");
    std::this_thread::sleep_for(milliseconds(50));
  }
}

void Group::Impl::MakeProcessGroup(const std::string& device) {
  const bool cuda = device.rfind("cuda", 0) == 0;
  backend = config.backend == "auto" ? (cuda ? "nccl" : "gloo") : config.backend;
  auto pg_store = c10::make_intrusive<c10d::PrefixStore>("pg", store);
  if (backend == "nccl") {
#ifdef PLEX_WITH_NCCL
    auto o = c10d::ProcessGroupNCCL::Options::create();
    o->timeout = timeout();
    pg = c10::make_intrusive<c10d::ProcessGroupNCCL>(pg_store, launch.rank, launch.world_size, o);
    device = torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(launch.local_rank));
    return;
#else
    throw DistributedError(
        "train.distributed.backend: nccl needs a CUDA LibTorch (this build has none; use gloo, or build against a "
        "CUDA LibTorch: docs/distributed.md)");
#endif
  }
  auto o = c10d::ProcessGroupGloo::Options::create(timeout());
  // The network interface: GLOO_SOCKET_IFNAME as in PyTorch; loopback for a one-node job on
  // 127.0.0.1; else the interface this host's name resolves to.
  if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname && *ifname)
    o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
  else if (launch.master_addr == "127.0.0.1" || launch.master_addr == "localhost")
    o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
  else
    o->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
  pg = c10::make_intrusive<c10d::ProcessGroupGloo>(pg_store, launch.rank, launch.world_size, o);
}

void Group::Impl::StartHeartbeat() {
  heartbeat = std::thread([this] {
    const std::string key = "heartbeat/" + std::to_string(launch.rank);
    std::unique_lock<std::mutex> lock(mu);
    while (!stop) {
      try {
        store->add(key, 1);
      } catch (const std::exception&) {
        return;  // the store is gone (rank 0 ended); the next collective says so
      }
      cv.wait_for(lock, milliseconds(1000), [this] { return stop; });
    }
  });
}

std::string Group::Impl::Diagnose() {
  const int me = launch.rank, n = launch.world_size;
  try {
    auto failed = [&]() -> std::string {
      for (int r = 0; r < n; ++r)
        if (r != me && store->check({"failed/" + std::to_string(r)})) {
          const auto msg = store->get("failed/" + std::to_string(r));
          return "rank " + std::to_string(r) + " failed: " + std::string(msg.begin(), msg.end());
        }
      return "";
    };
    if (auto f = failed(); !f.empty()) return f;
    std::vector<int64_t> before(n);
    for (int r = 0; r < n; ++r) before[r] = store->add("heartbeat/" + std::to_string(r), 0);
    // three missed beats name a rank as stopped; a failure report may still arrive meanwhile
    const double window_s = std::min(3.5, config.timeout_s);
    const auto until = Clock::now() + milliseconds(static_cast<int64_t>(window_s * 1000));
    while (Clock::now() < until) {
      std::this_thread::sleep_for(milliseconds(250));
      if (auto f = failed(); !f.empty()) return f;
    }
    std::vector<int> stopped;
    for (int r = 0; r < n; ++r)
      if (r != me && store->add("heartbeat/" + std::to_string(r), 0) == before[r]) stopped.push_back(r);
    if (!stopped.empty())
      return RankList(stopped) + " stopped: no heartbeat for " + Seconds(window_s) + " (killed or crashed)";
    return "";
  } catch (const std::exception&) {
    if (launch.agent_store) return "the rendezvous store at " + where + " (torchrun's agent) is gone";
    return me == 0 ? "" : "rank 0 stopped: the rendezvous store it hosts at " + where + " is gone";
  }
}

void Group::Impl::Fail(const std::string& what, const std::exception& e) {
  const std::string cause = Text(e);
  std::string named = Diagnose();
  if (named.empty())
    named = cause.find("imeout") != std::string::npos || cause.find("imed out") != std::string::npos
                ? "every rank is alive but one did not reach it within " + Seconds(config.timeout_s) +
                      " (train.distributed.timeout_s): " + cause
                : cause;
  throw DistributedError(Me() + ": " + what + " failed: " + named);
}

void Group::Impl::Run(const std::string& what, const std::vector<torch::Tensor>& tensors, bool broadcast, int root) {
  if (tensors.empty()) return;
  torch::NoGradGuard no_grad;  // parameters are broadcast in place
  const auto t0 = Clock::now();
  const int64_t cap = std::max<int64_t>(1, static_cast<int64_t>(config.bucket_mb * 1024 * 1024));
  struct Bucket {
    std::vector<torch::Tensor> members;
    torch::Tensor flat;
    c10::intrusive_ptr<c10d::Work> work;
  };
  std::vector<Bucket> buckets;
  int64_t open_bytes = 0;
  for (const auto& t : tensors) {
    TORCH_CHECK(t.defined(), "distributed ", what, ": an undefined tensor");
    const int64_t b = t.numel() * static_cast<int64_t>(t.element_size());
    if (buckets.empty() || open_bytes + b > cap || buckets.back().members.front().scalar_type() != t.scalar_type()) {
      buckets.emplace_back();
      open_bytes = 0;
    }
    buckets.back().members.push_back(t);
    open_bytes += b;
    bytes += broadcast ? 0 : b;
  }
  try {
    // all buckets in flight at once; one member that is contiguous goes as it is
    for (auto& bk : buckets) {
      if (bk.members.size() == 1 && bk.members[0].is_contiguous()) {
        bk.flat = bk.members[0];
      } else {
        std::vector<torch::Tensor> flat;
        for (const auto& m : bk.members) flat.push_back(m.reshape({-1}));
        bk.flat = torch::cat(flat);
      }
      std::vector<at::Tensor> io{bk.flat};
      if (broadcast) {
        c10d::BroadcastOptions o;
        o.rootRank = root;
        bk.work = pg->broadcast(io, o);
      } else {
        bk.work = pg->allreduce(io, c10d::AllreduceOptions{});
      }
    }
    for (auto& bk : buckets) bk.work->wait();
  } catch (const std::exception& e) {
    Fail(what, e);
  }
  for (auto& bk : buckets) {
    if (bk.flat.data_ptr() == bk.members[0].data_ptr() && bk.members.size() == 1) continue;
    int64_t off = 0;
    for (auto& m : bk.members) {
      m.copy_(bk.flat.narrow(0, off, m.numel()).view_as(m));
      off += m.numel();
    }
  }
  if (!broadcast) seconds += std::chrono::duration<double>(Clock::now() - t0).count();
}

Group::Group(const Launch& launch, const DistributedConfig& config, const std::string& device)
    : impl_(std::make_unique<Impl>()) {
  if (launch.world_size < 2) throw DistributedError("distributed::Group needs WORLD_SIZE >= 2");
  impl_->launch = launch;
  impl_->config = config;
  impl_->Connect();
  impl_->StartHeartbeat();
  impl_->Join();
  try {
    impl_->MakeProcessGroup(device);
  } catch (const DistributedError&) {
    throw;
  } catch (const std::exception& e) {
    impl_->Fail("making the " + impl_->backend + " process group", e);
  }
}

Group::~Group() = default;

int Group::rank() const { return impl_->launch.rank; }
int Group::size() const { return impl_->launch.world_size; }
int Group::local_rank() const { return impl_->launch.local_rank; }
const std::string& Group::backend() const { return impl_->backend; }

void Group::AllReduceSum(const std::vector<torch::Tensor>& tensors) { impl_->Run("all-reduce", tensors, false, 0); }

void Group::Broadcast(const std::vector<torch::Tensor>& tensors, int root) {
  impl_->Run("broadcast", tensors, true, root);
}

void Group::Barrier() {
  try {
    impl_->pg->barrier()->wait();
  } catch (const std::exception& e) {
    impl_->Fail("barrier", e);
  }
}

std::vector<double> Group::SumValues(const std::vector<double>& values) {
  auto t = torch::tensor(values, torch::kFloat64).to(impl_->device);
  AllReduceSum({t});
  t = t.cpu();
  return {t.data_ptr<double>(), t.data_ptr<double>() + t.numel()};
}

std::vector<double> Group::BroadcastValues(const std::vector<double>& values, int root) {
  auto t = torch::tensor(values, torch::kFloat64).to(impl_->device);
  Broadcast({t}, root);
  t = t.cpu();
  return {t.data_ptr<double>(), t.data_ptr<double>() + t.numel()};
}

void Group::ReportFailure(const std::string& message) noexcept {
  try {
    impl_->store->set("failed/" + std::to_string(impl_->launch.rank), Bytes(message));
  } catch (...) {}
}

int64_t Group::reduced_bytes() const { return impl_->bytes; }
double Group::reduce_seconds() const { return impl_->seconds; }

bool HasNccl() {
#ifdef PLEX_WITH_NCCL
  return true;
#else
  return false;
#endif
}

std::shared_ptr<Group> JoinFromEnvironment(const DistributedConfig& config, const std::string& device) {
  const Launch l = LaunchFromEnvironment();
  if (l.world_size < 2) return nullptr;
  return std::make_shared<Group>(l, config, device);
}

}  // namespace plex::distributed
