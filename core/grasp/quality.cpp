#include "core/grasp/quality.h"

#include <fmt/format.h>

#include "core/common/check.h"

namespace imap::grasp {

const char* ToString(QualityMetric metric) {
  return metric == QualityMetric::kLInf ? "linf" : "l1";
}

HullMargin CalcEpsilonQuality(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                              QualityData& data) {
  const int count = NumPrimitiveWrenches(static_cast<int>(contacts.size()), params);
  if (static_cast<int>(data.wrenches.size()) < count) data.wrenches.resize(count);
  const int n = CalcPrimitiveWrenches(contacts, params, data.wrenches);
  return CalcWrenchHullMargin(std::span<const Wrench>(data.wrenches.data(), n), HullMode::kEpsilon,
                              data.hull);
}

void CalcLInfWrenchPoints(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                          std::vector<Wrench>& primitive, std::vector<Wrench>& out) {
  const int num_contacts = static_cast<int>(contacts.size());
  const int count = NumPrimitiveWrenches(num_contacts, params);
  if (static_cast<int>(primitive.size()) < count) primitive.resize(count);
  CalcPrimitiveWrenches(contacts, params, primitive);
  const int per_contact = num_contacts == 0 ? 0 : count / num_contacts;  // m, or 1 without friction
  // (m + 1)^n, checked without overflow.
  long long total = 1;
  for (int i = 0; i < num_contacts; ++i) {
    total *= per_contact + 1;
    IMAP_CHECK_ARG(total <= kMaxLInfPoints,
                   fmt::format("L-infinity quality: (m + 1)^n = {}^{} sums exceed the limit {}; use fewer "
                               "cone edges or the L1 metric",
                               per_contact + 1, num_contacts, kMaxLInfPoints));
  }
  // Sums built contact by contact: after contact i, out holds every choice for contacts 0..i.
  out.assign(1, Wrench::Zero());
  out.reserve(static_cast<std::size_t>(total));
  for (int i = 0; i < num_contacts; ++i) {
    const std::size_t prev = out.size();
    for (int j = 0; j < per_contact; ++j) {
      const Wrench& w = primitive[static_cast<std::size_t>(i * per_contact + j)];
      for (std::size_t k = 0; k < prev; ++k) out.push_back(out[k] + w);
    }
  }
}

HullMargin CalcEpsilonQualityLInf(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                                  QualityData& data) {
  CalcLInfWrenchPoints(contacts, params, data.wrenches, data.sums);
  return CalcWrenchHullMargin(data.sums, HullMode::kEpsilon, data.hull);
}

HullMargin CalcEpsilonQuality(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                              QualityMetric metric, QualityData& data) {
  return metric == QualityMetric::kLInf ? CalcEpsilonQualityLInf(contacts, params, data)
                                        : CalcEpsilonQuality(contacts, params, data);
}

}  // namespace imap::grasp
