#include "impactkit/laws/contact_set.hpp"

#include <algorithm>
#include <stdexcept>

namespace impactkit::laws {

ContactSet::ContactSet(std::initializer_list<int> indices)
    : ContactSet(std::vector<int>(indices)) {}

ContactSet::ContactSet(std::vector<int> indices) : indices_(std::move(indices)) {
  for (int i : indices_) {
    if (i < 0) throw std::invalid_argument("contact index " + std::to_string(i) + " is negative");
  }
  std::sort(indices_.begin(), indices_.end());
  indices_.erase(std::unique(indices_.begin(), indices_.end()), indices_.end());
}

ContactSet ContactSet::all(int m) {
  std::vector<int> v(static_cast<std::size_t>(std::max(m, 0)));
  for (int i = 0; i < m; ++i) v[static_cast<std::size_t>(i)] = i;
  return ContactSet(std::move(v));
}

ContactSet ContactSet::fromMask(const std::vector<bool>& mask) {
  std::vector<int> v;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) v.push_back(static_cast<int>(i));
  }
  return ContactSet(std::move(v));
}

bool ContactSet::contains(int i) const {
  return std::binary_search(indices_.begin(), indices_.end(), i);
}

std::string ContactSet::toString() const {
  std::string s = "{";
  for (std::size_t k = 0; k < indices_.size(); ++k) {
    if (k) s += ",";
    s += std::to_string(indices_[k]);
  }
  return s + "}";
}

}  // namespace impactkit::laws
