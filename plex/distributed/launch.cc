#include "plex/distributed/launch.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

#include "plex/core/error.h"

namespace plex::distributed {

namespace {

const char* Env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

int IntVar(const char* name, int lo, int hi) {
  const char* v = Env(name);
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v, &end, 10);
  if (errno != 0 || end == v || *end != '\0' || x < lo || x > hi)
    throw UserError("environment variable " + std::string(name) + "='" + v + "': expected a whole number in [" +
                    std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(x);
}

}  // namespace

int FreeLocalPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw UserError(std::string("cannot open a socket to find a free port: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    close(fd);
    throw UserError(std::string("cannot find a free port: ") + std::strerror(errno));
  }
  close(fd);
  return ntohs(a.sin_port);
}

namespace {

std::string Status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

int Code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

Launch LaunchFromEnvironment() {
  Launch l;
  if (Env("RANK") || Env("WORLD_SIZE")) {
    if (!Env("RANK") || !Env("WORLD_SIZE"))
      throw UserError(std::string("environment: ") + (Env("RANK") ? "RANK" : "WORLD_SIZE") + " is set but " +
                      (Env("RANK") ? "WORLD_SIZE" : "RANK") + " is not (torchrun sets both)");
    l.source = "torchrun";
    l.world_size = IntVar("WORLD_SIZE", 1, 1 << 20);
    l.rank = IntVar("RANK", 0, l.world_size - 1);
    l.local_rank = Env("LOCAL_RANK") ? IntVar("LOCAL_RANK", 0, l.world_size - 1) : l.rank;
    const char* agent = Env("TORCHELASTIC_USE_AGENT_STORE");
    l.agent_store = agent && std::string(agent) == "True";
  } else if (Env("SLURM_PROCID") && Env("SLURM_NTASKS")) {
    l.source = "slurm";
    l.world_size = IntVar("SLURM_NTASKS", 1, 1 << 20);
    l.rank = IntVar("SLURM_PROCID", 0, l.world_size - 1);
    l.local_rank = Env("SLURM_LOCALID") ? IntVar("SLURM_LOCALID", 0, l.world_size - 1) : 0;
  } else {
    return l;
  }
  if (l.world_size > 1) {
    if (const char* addr = Env("MASTER_ADDR"))
      l.master_addr = addr;
    else if (l.source == "slurm")
      throw UserError("environment: SLURM_NTASKS=" + std::to_string(l.world_size) +
                      " but MASTER_ADDR is not set: export MASTER_ADDR (the first node's address) and MASTER_PORT "
                      "before srun (docs/distributed.md)");
    if (Env("MASTER_PORT")) l.master_port = IntVar("MASTER_PORT", 1, 65535);
  }
  return l;
}

int LaunchSelf(int nproc) {
  if (LaunchFromEnvironment().world_size > 1)
    throw UserError("--nproc " + std::to_string(nproc) +
                    ": this process is already one rank of a launched job (RANK / WORLD_SIZE are set)");
  std::vector<std::string> args;
  const auto own = OwnCommandLine();
  for (size_t i = 0; i < own.size(); ++i) {
    if (own[i] == "--nproc") {
      ++i;  // and its value
      continue;
    }
    if (own[i].rfind("--nproc=", 0) == 0) continue;
    args.push_back(own[i]);
  }
  return LaunchLocal(nproc, args);
}

std::vector<std::string> OwnCommandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  size_t start = 0;
  for (size_t i = 0; i < all.size(); ++i)
    if (all[i] == '\0') {
      args.push_back(all.substr(start, i - start));
      start = i + 1;
    }
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0 && !args.empty()) args[0] = std::string(exe, static_cast<size_t>(n));
  if (args.empty()) throw UserError("cannot read this program's command line (/proc/self/cmdline)");
  return args;
}

int LaunchLocal(int nproc, const std::vector<std::string>& argv, double grace_s) {
  if (nproc < 1) throw UserError("--nproc " + std::to_string(nproc) + ": must be >= 1");
  if (argv.empty()) throw UserError("LaunchLocal: no command");
  const std::string port = std::to_string(FreeLocalPort());
  std::fflush(stdout);
  std::fflush(stderr);
  std::vector<pid_t> pids(nproc, -1);
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = fork();
    if (pid < 0) {
      for (pid_t p : pids)
        if (p > 0) kill(p, SIGKILL);
      throw UserError(std::string("--nproc: fork failed: ") + std::strerror(errno));
    }
    if (pid == 0) {
      setenv("RANK", std::to_string(r).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("LOCAL_WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", port.c_str(), 1);
      unsetenv("TORCHELASTIC_USE_AGENT_STORE");
      std::vector<char*> cargv;
      for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
      cargv.push_back(nullptr);
      execv(cargv[0], cargv.data());
      std::fprintf(stderr, "plex: rank %d: cannot run %s: %s\n", r, cargv[0], std::strerror(errno));
      _exit(127);
    }
    pids[r] = pid;
  }
  int result = 0, failed_rank = -1, live = nproc;
  auto rank_of = [&](pid_t pid) {
    for (int r = 0; r < nproc; ++r)
      if (pids[r] == pid) return r;
    return -1;
  };
  using Clock = std::chrono::steady_clock;
  Clock::time_point failed_at;
  bool termed = false;
  while (live > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, failed_rank < 0 ? 0 : WNOHANG);
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) break;
    if (pid == 0) {  // a rank failed and others still run: give them time to say why, then end them
      const double since = std::chrono::duration<double>(Clock::now() - failed_at).count();
      if (since > 2 * grace_s) {
        for (int r = 0; r < nproc; ++r)
          if (pids[r] > 0) kill(pids[r], SIGKILL);
      } else if (since > grace_s && !termed) {
        for (int r = 0; r < nproc; ++r)
          if (pids[r] > 0) kill(pids[r], SIGTERM);
        termed = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    const int r = rank_of(pid);
    if (r < 0) continue;
    pids[r] = -1;
    --live;
    if (Code(status) != 0 && failed_rank < 0) {
      failed_rank = r;
      failed_at = Clock::now();
      result = Code(status);
      std::fprintf(stderr, "plex --nproc %d: rank %d %s; ending the other ranks\n", nproc, r, Status(status).c_str());
    }
  }
  return result;
}

}  // namespace plex::distributed
