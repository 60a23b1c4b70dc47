// Where a process sits in a data-parallel job, read the way PyTorch users launch one (no torch):
//   torchrun / torch.distributed   RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT
//                                  (TORCHELASTIC_USE_AGENT_STORE=True: torchrun's agent already
//                                  hosts the store at MASTER_ADDR:MASTER_PORT)
//   SLURM (srun), when RANK is unset   SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID; MASTER_ADDR and
//                                  MASTER_PORT must still be exported (docs/distributed.md)
//   neither                        one process
// and the local launcher behind `plex train --nproc N`.
#pragma once

#include <string>
#include <vector>

namespace plex::distributed {

struct Launch {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool agent_store = false;     // the store is hosted by torchrun's agent, not by rank 0
  std::string source = "none";  // torchrun | slurm | none
};

// The launch this process was started under; UserError naming the variable and its value when
// one is malformed or out of range (RANK >= WORLD_SIZE, a port outside 1..65535).
Launch LaunchFromEnvironment();

// Runs `argv` (argv[0] an executable path) as `nproc` local processes with RANK = LOCAL_RANK =
// 0..nproc-1, WORLD_SIZE = nproc, MASTER_ADDR = 127.0.0.1 and MASTER_PORT a free port, and
// waits for them. When one fails, the others get SIGTERM (SIGKILL after `grace_s`) and the
// launcher prints which rank failed and how. Returns 0 when all exit 0, else the first failed
// rank's exit code (128 + signal for a signal).
int LaunchLocal(int nproc, const std::vector<std::string>& argv, double grace_s = 10);

// A TCP port on 127.0.0.1 that nothing listens on now (the kernel's pick for port 0).
int FreeLocalPort();

// This program's own command line (from /proc/self/cmdline), for re-running itself.
std::vector<std::string> OwnCommandLine();

// `--nproc N` of the programs: this same command line without `--nproc N` (or `--nproc=N`),
// run by LaunchLocal as N ranks. UserError when this process already is a rank of a job.
int LaunchSelf(int nproc);

}  // namespace plex::distributed
