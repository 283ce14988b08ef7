#include "core/grasp/force_closure.h"

namespace imap::grasp {

bool IsForceClosure(std::span<const Contact> contacts, const WrenchSpaceParams& params, QualityData& data) {
  const int count = NumPrimitiveWrenches(static_cast<int>(contacts.size()), params);
  if (static_cast<int>(data.wrenches.size()) < count) data.wrenches.resize(count);
  const int n = CalcPrimitiveWrenches(contacts, params, data.wrenches);
  return CalcWrenchHullMargin(std::span<const Wrench>(data.wrenches.data(), n), HullMode::kForceClosureOnly,
                              data.hull)
      .force_closure;
}

}  // namespace imap::grasp
