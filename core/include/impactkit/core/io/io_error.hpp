#pragma once
/// \file
/// \brief The error type of every I/O or environment failure (a file or directory that cannot be
/// created, written, renamed or removed; a full disk; a closed stdout). The CLI maps it to exit
/// code 4, distinct from bad input (2) and numerical failure (3).

#include <stdexcept>

namespace impactkit::core {

/// An I/O or environment failure; the message names the path and what failed.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace impactkit::core
