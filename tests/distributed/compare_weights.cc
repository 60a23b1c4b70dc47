// plex_compare_weights A B TOL [IGNORED ...]: the largest difference between two checkpoints'
// parameters, leaving out those whose names contain an IGNORED string; exit 0 when it is at
// most TOL, 1 when it is larger or the parameters differ in name or shape, 2 on a bad
// argument. The distributed tests compare N-process runs with one process.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: plex_compare_weights CHECKPOINT_A CHECKPOINT_B TOLERANCE [IGNORED_NAME ...]\n");
    return 2;
  }
  try {
    const double tol = std::stod(argv[3]);
    auto a = plex::checkpoint::LoadPolicy(argv[1]);
    auto b = plex::checkpoint::LoadPolicy(argv[2]);
    const auto pa = a->named_parameters(), pb = b->named_parameters();
    if (pa.size() != pb.size()) {
      std::printf("different parameter counts: %zu vs %zu\n", pa.size(), pb.size());
      return 1;
    }
    double worst = 0;
    std::string where;
    size_t ignored = 0;
    for (const auto& p : pa) {
      bool skip = false;
      for (int i = 4; i < argc; ++i) skip = skip || p.key().find(argv[i]) != std::string::npos;
      if (skip) {
        ++ignored;
        continue;
      }
      const auto* q = pb.find(p.key());
      if (!q || q->sizes() != p.value().sizes()) {
        std::printf("parameter %s: missing or of another shape in %s\n", p.key().c_str(), argv[2]);
        return 1;
      }
      const double d = (p.value() - *q).abs().max().item<double>();
      if (!(d <= worst)) {
        worst = d;
        where = p.key();
      }
    }
    std::printf("max |a - b| = %.3g (%s) over %zu parameters (%zu ignored); tolerance %.3g\n", worst, where.c_str(),
                pa.size() - ignored, ignored, tol);
    return worst <= tol ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plex_compare_weights: %s\n", plex::DescribeError(e).c_str());
    return 2;
  }
}
