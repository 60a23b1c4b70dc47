#include "datasets/sampling/pixels.h"

namespace plex::datasets {

// the stride-3 loads vectorise only at -O3 (datasets/CMakeLists.txt); byte shuffles need
// AVX-512 BW, hence x86-64-v4 rather than avx512f
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void HwcToChw(const uint8_t* __restrict src,
                                                                                  int64_t H, int64_t W,
                                                                                  uint8_t* __restrict dst) {
  const int64_t plane = H * W;
  for (int64_t i = 0; i < plane; ++i) {
    dst[i] = src[3 * i];
    dst[plane + i] = src[3 * i + 1];
    dst[2 * plane + i] = src[3 * i + 2];
  }
}

}  // namespace plex::datasets
