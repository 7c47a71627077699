#pragma once
/// \file
/// \brief ContactSet: the set J of closed (active) contacts of an impact, numbered from 0.

#include <initializer_list>
#include <string>
#include <vector>

namespace impactkit::laws {

/// A set of contact indices in 0..m-1, kept sorted and unique. It names which contacts are
/// closed at an impact (g_i = 0 for geometric constraints, chi_i = 1 for switched ones).
class ContactSet {
 public:
  ContactSet() = default;
  ContactSet(std::initializer_list<int> indices);
  explicit ContactSet(std::vector<int> indices);

  /// All contacts 0..m-1.
  static ContactSet all(int m);
  /// The set {i : mask[i]}.
  static ContactSet fromMask(const std::vector<bool>& mask);

  [[nodiscard]] int size() const { return static_cast<int>(indices_.size()); }
  [[nodiscard]] bool empty() const { return indices_.empty(); }
  [[nodiscard]] bool contains(int i) const;
  [[nodiscard]] const std::vector<int>& indices() const { return indices_; }
  [[nodiscard]] int operator[](int k) const { return indices_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] auto begin() const { return indices_.begin(); }
  [[nodiscard]] auto end() const { return indices_.end(); }
  /// Largest index + 1 (0 for the empty set): the set fits a system with at least this many
  /// contacts.
  [[nodiscard]] int requiredContacts() const { return empty() ? 0 : indices_.back() + 1; }
  /// "{0,1}".
  [[nodiscard]] std::string toString() const;

  friend bool operator==(const ContactSet&, const ContactSet&) = default;

 private:
  std::vector<int> indices_;
};

}  // namespace impactkit::laws
