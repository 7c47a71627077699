/// \file
/// \brief nlohmann::json -> Python objects (json_to_python.hpp).

#include "json_to_python.hpp"

#include <nlohmann/json.hpp>

namespace impactkit::python {

namespace py = pybind11;

py::object jsonToPython(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(value.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(value.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(value.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(value.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const auto& item : value) out.append(jsonToPython(item));
      return py::object(std::move(out));
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (auto it = value.begin(); it != value.end(); ++it)
        out[py::str(it.key())] = jsonToPython(it.value());
      return py::object(std::move(out));
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  return py::none();
}

}  // namespace impactkit::python
