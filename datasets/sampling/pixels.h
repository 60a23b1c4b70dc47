// Pixel layout conversions on the batch-assembly hot path. Torch-free.
#pragma once

#include <cstdint>

namespace plex::datasets {

// One image's interleaved RGB [H,W,3] (as stored) to planes [3,H,W] (as models read it).
// Compiled at -O3 for AVX-512 (BW), AVX2 and the baseline, chosen at load time: 13 GB/s on this
// project's machine against 2.6 GB/s for the plain loop at -O2, so a 31-frame 84x84 window takes
// ~50 us instead of ~250 (docs/datasets.md, "Measured").
void HwcToChw(const uint8_t* src, int64_t H, int64_t W, uint8_t* dst);

}  // namespace plex::datasets
