#include "impactkit/laws/constraint_kind.hpp"

#include <cmath>
#include <stdexcept>

namespace impactkit::laws {

std::string toString(ConstraintKind kind) {
  return std::string(enumName(kind));
}

std::vector<bool> chiGeneratedByGap(const Eigen::Ref<const Eigen::VectorXd>& g,
                                    double gap_tolerance) {
  std::vector<bool> chi(static_cast<std::size_t>(g.size()));
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    chi[static_cast<std::size_t>(i)] = std::abs(g(i)) <= gap_tolerance;
  }
  return chi;
}

ContactSet activeContacts(ConstraintKind kind, int contacts, const std::vector<bool>& chi,
                          const Eigen::Ref<const Eigen::VectorXd>& g, double gap_tolerance) {
  switch (kind) {
    case ConstraintKind::Kinematic:
      return ContactSet::all(contacts);
    case ConstraintKind::SwitchedKinematic:
      if (static_cast<int>(chi.size()) != contacts) {
        throw std::invalid_argument("chi has " + std::to_string(chi.size()) + " entries for " +
                                    std::to_string(contacts) + " contacts");
      }
      return ContactSet::fromMask(chi);
    case ConstraintKind::Geometric:
      if (g.size() != contacts) {
        throw std::invalid_argument("g has " + std::to_string(g.size()) + " entries for " +
                                    std::to_string(contacts) + " contacts");
      }
      return ContactSet::fromMask(chiGeneratedByGap(g, gap_tolerance));
  }
  return {};
}

}  // namespace impactkit::laws
