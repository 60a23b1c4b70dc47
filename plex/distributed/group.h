// A data-parallel process group on torch.distributed's c10d: a TCPStore rendezvous, then
// ProcessGroupGloo (CPU) or ProcessGroupNCCL (CUDA LibTorch builds), the engine PyTorch's own
// DistributedDataParallel runs on (docs/distributed.md).
//
// Faults end every process with an error that names the rank, never a hang:
//   - joining: every rank announces itself in the store; a rank missing after timeout_s is named
//     ("rank 1 of 2 did not join within 30 s").
//   - a rank that fails: its program calls ReportFailure(message) before exiting; the others'
//     next collective fails and they report "rank 1 failed: <message>".
//   - a rank that dies (killed, crashed): each rank bumps a heartbeat counter in the store every
//     second from a thread of its own; a failed collective looks for a counter that stopped
//     ("rank 1 stopped: no heartbeat for 3 s") or a store that went away with rank 0.
// Every such error is a DistributedError (a UserError: programs exit with status 2).
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "plex/core/error.h"
#include "plex/distributed/config.h"
#include "plex/distributed/launch.h"

namespace plex::distributed {

struct DistributedError : UserError {
  using UserError::UserError;
};

class Group {
 public:
  // Joins the job described by `launch` (world_size >= 2). `device` is train.device: it picks
  // the backend for backend "auto" and the device of the collectives' buffers.
  Group(const Launch& launch, const DistributedConfig& config, const std::string& device);
  ~Group();
  Group(const Group&) = delete;
  Group& operator=(const Group&) = delete;

  int rank() const;
  int size() const;
  int local_rank() const;              // this process's index on its node (a CUDA run's device index)
  const std::string& backend() const;  // gloo | nccl

  // Element-wise sum over ranks, in place. Tensors share one device and dtype; they are packed
  // into flat buckets of at most bucket_mb (one collective each, all in flight at once).
  void AllReduceSum(const std::vector<torch::Tensor>& tensors);
  // Rank `root`'s values into every rank's tensors, in place (bucketed the same way).
  void Broadcast(const std::vector<torch::Tensor>& tensors, int root = 0);
  void Barrier();

  // A few numbers (counts, losses, scores, flags) summed over ranks / taken from `root`, in
  // double precision, through a buffer on the backend's device (NCCL wants CUDA tensors).
  std::vector<double> SumValues(const std::vector<double>& values);
  std::vector<double> BroadcastValues(const std::vector<double>& values, int root = 0);

  // Tells the other ranks why this one is about to exit (best effort, never throws).
  void ReportFailure(const std::string& message) noexcept;

  // Totals since the group was made: bytes summed by AllReduceSum and the seconds it took.
  int64_t reduced_bytes() const;
  double reduce_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Whether this build has ProcessGroupNCCL (a CUDA LibTorch).
bool HasNccl();

// The group of a program launched under torchrun, SLURM or `--nproc`; nullptr when the launch
// has one process. What a main calls once, before it builds trainers.
std::shared_ptr<Group> JoinFromEnvironment(const DistributedConfig& config, const std::string& device);

}  // namespace plex::distributed
