// Process-wide settings that decide CPU training speed more than any kernel (measured in
// docs/benchmarks.md, "Allocator and BLAS threads"). No torch here: OpenBLAS is found at run
// time, so torch-free programs link this too. Programs that run LibTorch call
// plex::ConfigureProcess (plex/models/process.h), which adds torch's threads.
//
// These settings are a program's business, made by its main, never by a library: they hold for
// every thread and every library of the process, so a library call that changed them would
// override what its caller chose (a test main running many trainers, an application that embeds
// plex with its own thread pools) and leave the change behind. The libraries work without
// them, only untuned.
#pragma once

#include <string>

namespace plex {

// glibc serves every allocation above 32 MiB with a fresh mmap and returns it on free, so a
// training step that allocates gigabytes of activations page-faults through all of them
// again at every step: 8x slower steps for the CPU model at batch 32. This keeps freed memory
// in the heap (no mmap, no trimming), and in one heap: glibc gives other threads arenas of
// 64 MiB heaps and unmaps a heap that empties whatever the trim threshold, so a loader thread's
// 21 MiB image batches page-faulted in afresh every few batches (1 loader thread on one core:
// ~600 instead of ~6,700 windows/s). Idempotent; call before the first step and before
// starting threads.
void KeepFreedMemory();

// Sets OpenBLAS's own thread pool (separate from torch's intra-op threads) when OpenBLAS is
// the BLAS in use; its threads spin while waiting, which costs more than they give on a
// busy 2-core machine. Returns false when no OpenBLAS is loaded.
bool SetBlasThreads(int threads);

// OpenBLAS's kernel family in use ("Haswell", "SkylakeX", ...; OPENBLAS_CORETYPE overrides
// its own choice), for benchmark records; "" when OpenBLAS is not loaded.
std::string BlasCoreName();

}  // namespace plex
