#include "core/grasp/qhull_epsilon.h"

// The reentrant C API: libqhullcpp's headers do not compile as C++20.
extern "C" {
#include <libqhull_r/qhull_ra.h>
}
#include <libqhullcpp/QhullQh.h>

#include <csetjmp>
#include <memory>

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
  // Run on an orgQhull::QhullQh, not a plain qhT: once libqhullcpp is loaded (the
  // geometry library's hull uses it) its qh_fprintf replaces qhull_r's and exits the
  // process when Qhull prints for a plain qhT (see core/geometry/hull.cpp).
  const auto qhull = std::make_unique<orgQhull::QhullQh>();  // frees Qhull's memory when it ends
  qhT* qh = qhull.get();
  char command[128];
  std::snprintf(command, sizeof(command), "qhull %s", options);
  // Qhull's diagnostics for flat inputs are expected outcomes: send them to /dev/null.
  static FILE* const sink = std::fopen("/dev/null", "w");
  if (sink != nullptr) qh->ferr = qh->qhmem.ferr = sink;
  // qh_new_qhull without its re-initialisation of qh (which would clear QhullQh's
  // ISqhullQh); errors longjmp back here. Only C calls between setjmp and longjmp.
  int exitcode = setjmp(qh->errexit);
  if (exitcode == 0) {
    qh->NOerrexit = False;
    qh_initflags(qh, command);
    qh_init_B(qh, coords.data(), static_cast<int>(w.size()), 6, False);
    qh_qhull(qh);
    qh_check_output(qh);
    qh_prepare_output(qh);
  }
  qh->NOerrexit = True;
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
  return out;
}

}  // namespace imap::grasp
