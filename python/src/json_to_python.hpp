#pragma once
/// \file
/// \brief A JSON value (a summary.json, a report.json as the libraries build it) as Python
/// objects: objects -> dict, arrays -> list, numbers -> int or float (the same double: no text
/// round trip), strings, booleans, null -> None.

#include <pybind11/pybind11.h>

#include <nlohmann/json_fwd.hpp>

namespace impactkit::python {

[[nodiscard]] pybind11::object jsonToPython(const nlohmann::json& value);

}  // namespace impactkit::python
