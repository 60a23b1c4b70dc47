// Process-wide settings that decide CPU training speed more than any kernel (measured in
// docs/benchmarks.md, "Allocator and BLAS threads"). No torch here.
#pragma once

namespace plex {

// glibc serves every allocation above 32 MiB with a fresh mmap and returns it on free, so a
// training step that allocates gigabytes of activations page-faults through all of them
// again at every step: 8x slower steps for the CPU model at batch 32. This keeps freed memory
// in the heap (no mmap, no trimming). Idempotent; call before the first step.
void KeepFreedMemory();

// Sets OpenBLAS's own thread pool (separate from torch's intra-op threads) when OpenBLAS is
// the BLAS in use; its threads spin while waiting, which costs more than they give on a
// busy 2-core machine. Returns false when no OpenBLAS is loaded.
bool SetBlasThreads(int threads);

}  // namespace plex
