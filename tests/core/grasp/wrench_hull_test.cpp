#include "core/grasp/wrench_hull.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "core/grasp/qhull_epsilon.h"
#include "core/grasp/quality.h"
#include "random_grasps.h"

namespace imap::grasp {
namespace {

// Fast exact search vs a full Qhull hull on random 2..6-contact grasps.
TEST(WrenchHullTest, DevAgreement) {
  Rng rng(42);
  QualityData data;
  double max_diff = 0;
  int fc = 0, n = 0, fallbacks = 0;
  double t_fast = 0, t_qh = 0;
  for (int it = 0; it < 500; ++it) {
    const int nc = 3;
    auto g = testing::MakeRandomGrasp(rng, nc);
    const int count = NumPrimitiveWrenches(nc, g.params);
    std::vector<Wrench> w(count);
    CalcPrimitiveWrenches(g.contacts, g.params, w);
    auto t0 = std::chrono::steady_clock::now();
    const HullMargin a = CalcWrenchHullMargin(w, HullMode::kEpsilon, data.hull);
    auto t1 = std::chrono::steady_clock::now();
    const HullMargin b = CalcWrenchHullMarginQhull(w, getenv("QOPT") ? getenv("QOPT") : "Qt");
    auto t2 = std::chrono::steady_clock::now();
    t_fast += std::chrono::duration<double>(t1 - t0).count();
    t_qh += std::chrono::duration<double>(t2 - t1).count();
    max_diff = std::max(max_diff, std::abs(a.epsilon - b.epsilon));
    fc += b.force_closure;
    fallbacks += a.used_fallback;
    ++n;
    if (std::abs(a.epsilon - b.epsilon) > 1e-9) std::printf("it %d: fast %.12f qhull %.12f facets %d/%d\n", it, a.epsilon, b.epsilon, a.num_facets, b.num_facets);
  }
  std::printf("n=%d fc=%d maxdiff=%.3e fallbacks=%d fast %.2f us qhull %.2f us\n", n, fc, max_diff, fallbacks,
              1e6 * t_fast / n, 1e6 * t_qh / n);
}

}  // namespace
}  // namespace imap::grasp
