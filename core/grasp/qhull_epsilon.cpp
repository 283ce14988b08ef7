#include "core/grasp/qhull_epsilon.h"

// The reentrant C API: libqhullcpp's headers do not compile as C++20.
extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <cstdio>
#include <limits>
#include <vector>

namespace imap::grasp {

HullMargin CalcWrenchHullMarginQhull(std::span<const Wrench> w, const char* options) {
  HullMargin out;
  if (w.size() < 7) return out;
  std::vector<coordT> coords(w.size() * 6);
  for (std::size_t i = 0; i < w.size(); ++i)
    for (int k = 0; k < 6; ++k) coords[i * 6 + k] = w[i][k];
  qhT qh_qh;
  qhT* qh = &qh_qh;
  QHULL_LIB_CHECK
  qh_zero(qh, nullptr);
  char command[128];
  std::snprintf(command, sizeof(command), "qhull %s", options);
  // Qhull's diagnostics for flat inputs are expected outcomes: send them to /dev/null
  // (a null errfile would mean stderr).
  static FILE* const sink = std::fopen("/dev/null", "w");
  const int exitcode = qh_new_qhull(qh, 6, static_cast<int>(w.size()), coords.data(), False, command,
                                    nullptr, sink);
  if (exitcode == 0) {
    double best = std::numeric_limits<double>::infinity();
    Wrench best_n = Wrench::Zero();
    int facets = 0;
    facetT* facet;
    FORALLfacets {
      ++facets;
      const double d = -facet->offset;  // n . x + offset <= 0 inside, |n| = 1
      if (d < best) {
        best = d;
        for (int k = 0; k < 6; ++k) best_n[k] = facet->normal[k];
      }
    }
    out.num_facets = facets;
    if (best > kHullTolerance && best < std::numeric_limits<double>::infinity()) {
      out.force_closure = true;
      out.epsilon = best;
      out.worst_direction = best_n;
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  return out;
}

}  // namespace imap::grasp
