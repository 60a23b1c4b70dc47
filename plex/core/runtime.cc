#include "plex/core/runtime.h"

#include <dlfcn.h>
#include <malloc.h>

namespace plex {

void KeepFreedMemory() {
  static const bool done = [] {
    mallopt(M_MMAP_MAX, 0);              // large blocks from the heap too
    mallopt(M_TRIM_THRESHOLD, 1 << 30);  // keep up to 1 GiB of free heap top
    mallopt(M_ARENA_MAX, 1);             // every thread allocates from that heap (see the header)
    return true;
  }();
  (void)done;
}

bool SetBlasThreads(int threads) {
  using Fn = void (*)(int);
  auto fn = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (!fn) return false;
  fn(threads < 1 ? 1 : threads);
  return true;
}

std::string BlasCoreName() {
  using Fn = char* (*)();
  auto fn = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  return fn ? std::string(fn()) : std::string();
}

}  // namespace plex
