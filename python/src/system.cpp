/// \file
/// \brief impactkit.System (docs/python.md): a validated linear Lagrangian system with
/// unilateral constraints (eqs. 2-4), from a system file, a built-in example or matrices, with
/// read-only numpy views of its matrices and derived quantities (the Delassus matrix G of
/// eq. 19), and the shared conversions of arrays.hpp.

#include <fmt/format.h>

#include <cmath>
#include <sstream>

#include <pybind11/stl.h>

#include "arrays.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/validation.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::python {

namespace {

/// obj as a C-contiguous float64 array, refusing unsafe dtypes (arrays.hpp).
py::array_t<double, py::array::c_style> floatArray(py::handle obj, const std::string& field) {
  const py::module_ numpy = py::module_::import("numpy");
  py::array arr;
  try {
    arr = numpy.attr("asarray")(obj);
  } catch (py::error_already_set& e) {
    throw KeywordError(field, std::string("not an array of numbers (") + e.what() + ")");
  }
  const char kind = arr.dtype().kind();
  // Integers and floats convert to float64 exactly or by widening (int64 beyond 2^53 rounds,
  // as Python's float() does); float128 would lose digits, complex its imaginary part, object
  // and string arrays have no numeric meaning, bool is not a quantity.
  if (!((kind == 'f' && arr.dtype().itemsize() <= 8) || kind == 'i' || kind == 'u')) {
    throw KeywordError(field, fmt::format("dtype {} is not a real number type (expected float64 "
                                          "or an integer or float type that converts safely)",
                                          std::string(py::str(arr.dtype()))));
  }
  auto out = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  if (!out) throw py::error_already_set();
  const double* data = out.data();
  for (py::ssize_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(data[i])) {
      throw KeywordError(field, fmt::format("entry {} is not finite ({})", i, data[i]));
    }
  }
  return out;
}

/// "2 x 3" for messages.
std::string shapeText(const py::array& a) {
  std::string s;
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? " x " : "") + std::to_string(a.shape(d));
  return a.ndim() == 0 ? "a scalar" : s;
}

py::object getKey(const py::dict& d, const char* key) {
  return d.contains(key) ? py::reinterpret_borrow<py::object>(d[key]) : py::none();
}

/// A harmonic {"amplitude": [...], "omega": w, "phase": p}, or a list of them, as in a system
/// file; None: the zero signal.
core::HarmonicSignal signalArg(py::handle obj, int dimension, const std::string& field) {
  if (obj.is_none()) return core::HarmonicSignal(dimension);
  std::vector<py::dict> items;
  if (py::isinstance<py::dict>(obj)) {
    items.push_back(py::reinterpret_borrow<py::dict>(obj));
  } else if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    for (auto item : obj) {
      if (!py::isinstance<py::dict>(item))
        throw KeywordError(field,
                           "expected a harmonic {amplitude, omega, phase} or a list of them");
      items.push_back(py::reinterpret_borrow<py::dict>(item));
    }
  } else {
    throw KeywordError(field, "expected a harmonic {amplitude, omega, phase} or a list of them");
  }
  std::vector<core::Harmonic> terms;
  for (std::size_t k = 0; k < items.size(); ++k) {
    const std::string at = items.size() > 1 ? fmt::format("{}[{}]", field, k) : field;
    for (auto key : items[k]) {
      const std::string name = py::str(key.first);
      if (name != "amplitude" && name != "omega" && name != "phase" && name != "type")
        throw KeywordError(at, "unknown key '" + name + "' (known: amplitude, omega, phase)");
    }
    core::Harmonic h;
    if (!items[k].contains("amplitude")) throw KeywordError(at, "amplitude is required");
    h.amplitude = vectorArg(getKey(items[k], "amplitude"), at + ".amplitude", dimension);
    const py::object omega = getKey(items[k], "omega");
    const py::object phase = getKey(items[k], "phase");
    h.omega = omega.is_none() ? 0.0 : vectorArg(omega, at + ".omega", 1)(0);
    h.phase = phase.is_none() ? 0.0 : vectorArg(phase, at + ".phase", 1)(0);
    terms.push_back(std::move(h));
  }
  return core::HarmonicSignal(dimension, std::move(terms));
}

/// {"q0": ..., "u0": ...} or a pair (q0, u0); None: no state.
std::optional<core::InitialState> stateArg(py::handle obj, const std::string& field) {
  if (obj.is_none()) return std::nullopt;
  core::InitialState s;
  if (py::isinstance<py::dict>(obj)) {
    const auto d = py::reinterpret_borrow<py::dict>(obj);
    for (auto key : d) {
      const std::string name = py::str(key.first);
      if (name != "q0" && name != "u0")
        throw KeywordError(field, "unknown key '" + name + "' (known: q0, u0)");
    }
    if (!d.contains("q0") || !d.contains("u0")) throw KeywordError(field, "needs q0 and u0");
    s.q0 = vectorArg(getKey(d, "q0"), field + ".q0");
    s.u0 = vectorArg(getKey(d, "u0"), field + ".u0");
  } else if ((py::isinstance<py::tuple>(obj) || py::isinstance<py::list>(obj)) &&
             py::len(obj) == 2) {
    s.q0 = vectorArg(py::object(obj[py::int_(0)]), field + ".q0");
    s.u0 = vectorArg(py::object(obj[py::int_(1)]), field + ".u0");
  } else {
    throw KeywordError(field, "expected {'q0': ..., 'u0': ...} or a pair (q0, u0)");
  }
  return s;
}

core::ValidationOptions validationOptions(int max_dofs) {
  core::ValidationOptions v;
  if (max_dofs < 1 || max_dofs > 100000)
    throw KeywordError("max_dofs", fmt::format("{} (must be in 1..100000)", max_dofs));
  v.max_dofs = max_dofs;
  return v;
}

SystemHandle makeHandle(core::SystemDescription d, int max_dofs, std::string label) {
  const auto validation = validationOptions(max_dofs);
  if (d.dofs() > max_dofs) {
    throw KeywordError("max_dofs", fmt::format("M: {} degrees of freedom, above the limit of {} "
                                               "(max_dofs raises it)",
                                               d.dofs(), max_dofs));
  }
  // Validation and the factorisations of M and G: without the GIL (seconds for f = 500).
  std::shared_ptr<const core::LinearLagrangianSystem> system;
  {
    const py::gil_scoped_release release;
    system = std::make_shared<const core::LinearLagrangianSystem>(std::move(d), validation);
  }
  return SystemHandle{std::move(system), std::move(label)};
}

SystemHandle fromFile(const py::object& path_obj, double max_file_size, int max_dofs) {
  std::string path;
  try {
    path = py::str(py::module_::import("os").attr("fspath")(path_obj));
  } catch (py::error_already_set& e) {
    throw KeywordError("path", std::string("expected a path (str or os.PathLike): ") + e.what());
  }
  if (!(max_file_size > 0.0 && max_file_size <= 4096.0))
    throw KeywordError("max_file_size",
                       fmt::format("{:g} (must be in (0, 4096] MiB)", max_file_size));
  core::SystemDescription d;
  {
    const py::gil_scoped_release release;
    d = core::readSystemFile(
        path, static_cast<std::uintmax_t>(std::floor(max_file_size * 1024.0 * 1024.0)),
        "max_file_size raises it");
  }
  try {
    return makeHandle(std::move(d), max_dofs, path);
  } catch (const core::ValidationError& e) {
    // As the CLI reports it: the file before the field (.field is the field).
    throw KeywordError::withText(e.field(), path + ": " + e.what());
  }
}

SystemHandle fromExample(const std::string& name, const py::kwargs& kwargs) {
  KeywordOptions o("example", kwargs);
  core::ExampleVariant variant;
  variant.node = o.integer("node", 0);
  variant.beam_stop = o.text("beam_stop", "");
  variant.modes = o.optionalInteger("modes");
  variant.contacts = o.optionalInteger("contacts");
  const int max_dofs = o.integer("max_dofs", core::ValidationOptions{}.max_dofs);
  o.finish();
  return withKeywords(
      "example", [&] { return makeHandle(core::exampleByName(name, variant), max_dofs, name); });
}

SystemHandle fromMatrices(const py::kwargs& kwargs) {
  KeywordOptions o("System", kwargs);
  core::SystemDescription d;
  for (const char* required : {"M", "C", "K", "W", "restitution"}) {
    if (!o.has(required)) throw KeywordError(required, "required");
  }
  d.name = o.text("name", "");
  d.M = matrixArg(o.raw("M"), "M");
  d.C = matrixArg(o.raw("C"), "C");
  d.K = matrixArg(o.raw("K"), "K");
  d.W = matrixArg(o.raw("W"), "W");
  const int f = d.dofs();
  const int m = d.contacts();
  d.g_r = o.has("g_r") ? vectorArg(o.raw("g_r"), "g_r", m) : Eigen::VectorXd::Zero(m);
  d.forcing = signalArg(o.raw("forcing"), f, "forcing");
  d.gap_offset = signalArg(o.raw("gap_offset"), m, "gap_offset");
  d.impact_law.kind = withKeywords(
      "System", [&] { return laws::impactLawKindFromString(o.text("law", "poisson"), "law"); });
  d.impact_law.restitution = vectorArg(o.raw("restitution"), "restitution", m);
  d.master = stateArg(o.raw("master"), "master");
  d.slave = stateArg(o.raw("slave"), "slave");
  d.allow_undamped = o.flag("allow_undamped", false);
  const int max_dofs = o.integer("max_dofs", core::ValidationOptions{}.max_dofs);
  o.finish();
  // ValidationError's field is the keyword's own path ("K", "master.q0").
  return makeHandle(std::move(d), max_dofs, "System(...)");
}

}  // namespace

// ---- arrays.hpp ----

Eigen::MatrixXd matrixArg(py::handle obj, const std::string& field) {
  const auto a = floatArray(obj, field);
  if (a.ndim() != 2)
    throw KeywordError(field, "expected a matrix (2-d array), got " + shapeText(a));
  Eigen::MatrixXd out(a.shape(0), a.shape(1));
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t j = 0; j < a.shape(1); ++j) out(i, j) = r(i, j);
  return out;
}

Eigen::VectorXd vectorArg(py::handle obj, const std::string& field, int size) {
  const auto a = floatArray(obj, field);
  if (a.ndim() > 1) throw KeywordError(field, "expected a vector (1-d array), got " + shapeText(a));
  Eigen::VectorXd out(a.size());
  for (py::ssize_t i = 0; i < a.size(); ++i) out(i) = a.data()[i];
  if (size >= 0 && out.size() != size)
    throw KeywordError(field, fmt::format("{} entries, expected {}", out.size(), size));
  return out;
}

py::array readOnlyView(const Eigen::MatrixXd& x, py::handle owner) {
  const auto s = static_cast<py::ssize_t>(sizeof(double));
  py::array a(py::dtype::of<double>(), {x.rows(), x.cols()}, {s, s * x.rows()}, x.data(), owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

py::array readOnlyView(const Eigen::VectorXd& x, py::handle owner) {
  py::array a(py::dtype::of<double>(), {x.size()}, {static_cast<py::ssize_t>(sizeof(double))},
              x.data(), owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

py::array toArray(const Eigen::VectorXd& x) {
  py::array_t<double> a(x.size());
  std::copy(x.data(), x.data() + x.size(), a.mutable_data());
  py::array out = std::move(a);
  return out;
}

KeywordOptions::KeywordOptions(std::string function, const py::kwargs& kwargs)
    : function_(std::move(function)), kwargs_(kwargs) {}

bool KeywordOptions::has(const std::string& name) {
  known_.insert(name);
  return kwargs_.contains(name) && !kwargs_[py::str(name)].is_none();
}

py::object KeywordOptions::raw(const std::string& name) {
  return has(name) ? py::reinterpret_borrow<py::object>(kwargs_[py::str(name)]) : py::none();
}

double KeywordOptions::number(const std::string& name, double fallback) {
  if (!has(name)) return fallback;
  const py::object v = kwargs_[py::str(name)];
  if (!py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v) &&
      !py::hasattr(v, "__float__"))
    throw KeywordError(
        name, "expected a number, got " + std::string(py::str(v.get_type().attr("__name__"))));
  if (py::isinstance<py::bool_>(v)) throw KeywordError(name, "expected a number, got bool");
  if (py::hasattr(v, "imag") && !py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v) &&
      v.attr("imag").cast<double>() != 0.0)
    throw KeywordError(name, "expected a real number");
  return v.cast<double>();
}

int KeywordOptions::integer(const std::string& name, int fallback) {
  if (!has(name)) return fallback;
  const py::object v = kwargs_[py::str(name)];
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw KeywordError(
        name, "expected an integer, got " + std::string(py::str(v.get_type().attr("__name__"))));
  const long long value = v.attr("__index__")().cast<long long>();
  if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
    throw KeywordError(name, fmt::format("{} is out of range", value));
  return static_cast<int>(value);
}

std::optional<int> KeywordOptions::optionalInteger(const std::string& name) {
  if (!has(name)) return std::nullopt;
  return integer(name, 0);
}

bool KeywordOptions::flag(const std::string& name, bool fallback) {
  if (!has(name)) return fallback;
  const py::object v = kwargs_[py::str(name)];
  if (!py::isinstance<py::bool_>(v) &&
      !(py::hasattr(v, "dtype") && std::string(py::str(v.attr("dtype"))) == "bool"))
    throw KeywordError(name, "expected True or False");
  return v.cast<bool>();
}

std::string KeywordOptions::text(const std::string& name, const std::string& fallback) {
  if (!has(name)) return fallback;
  const py::object v = kwargs_[py::str(name)];
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::hasattr(v, "__fspath__")) return py::str(v.attr("__fspath__")()).cast<std::string>();
  throw KeywordError(
      name, "expected a string, got " + std::string(py::str(v.get_type().attr("__name__"))));
}

void KeywordOptions::finish() const {
  for (auto item : kwargs_) {
    const std::string name = py::str(item.first);
    if (known_.count(name) == 0) {
      std::string known;
      for (const auto& k : known_) known += (known.empty() ? "" : ", ") + k;
      throw KeywordError(name, "unknown option of " + function_ + " (known: " + known + ")");
    }
  }
}

const SystemHandle& systemArg(py::handle obj) {
  try {
    return obj.cast<const SystemHandle&>();
  } catch (const py::cast_error&) {
    throw KeywordError("system", "expected an impactkit.System, got " +
                                     std::string(py::str(obj.get_type().attr("__name__"))));
  }
}

// ---- impactkit.System ----

void bindSystem(py::module_& m) {
  py::class_<SystemHandle> cls(m, "System", R"doc(
A linear Lagrangian system with unilateral constraints (eqs. 2-4), validated and factorised:

    M u' + C u + K q = W lambda + f(t),   g = W^T q + g_r + r(t) >= 0

Build one with System.from_file(path), System.example(name, **variant) or
System(M=..., C=..., K=..., W=..., restitution=..., [g_r, forcing, gap_offset, law, master,
slave, name, allow_undamped, max_dofs]) -- the keys of a system file (docs/system-file.md),
with the same validation (core::validate): bad input raises impactkit.InputError naming the
field. Matrices and derived quantities are read-only numpy arrays.
)doc");
  cls.def(py::init([](const py::kwargs& kwargs) { return fromMatrices(kwargs); }),
          R"doc(System(M, C, K, W, restitution, g_r=zeros, forcing=None, gap_offset=None,
law='poisson', master=None, slave=None, name='', allow_undamped=False, max_dofs=500)

Keywords only. M, C, K: f x f; W: f x m (its columns are the contacts); restitution, g_r: m;
forcing (size f) and gap_offset (size m): a harmonic {'amplitude': [...], 'omega': w,
'phase': p} or a list of them; master, slave: {'q0': [...], 'u0': [...]} or a pair (q0, u0);
law: 'poisson' | 'newton'. Arrays: float64 or a type that converts safely (integers,
float32); complex, object, string or bool arrays and non-finite entries are refused.)doc");
  cls.def_static("from_file", &fromFile, py::arg("path"), py::arg("max_file_size") = 32.0,
                 py::arg("max_dofs") = core::ValidationOptions{}.max_dofs,
                 "Reads and validates a system file (YAML or JSON, docs/system-file.md); "
                 "max_file_size in MiB, in (0, 4096]. InputError names the file, line and field.");
  cls.def_static(
      "example", &fromExample, py::arg("name"),
      R"doc(example(name, node=None, beam_stop=None, modes=None, contacts=None, max_dofs=500)

A built-in example: 'double-mass' (Example 1), 'beam' (Example 2), 'impact-oscillator'. The beam
only: node 1 | 2 (the node of mode 3 carrying the support, default 2), beam_stop 'fixed' |
'moving', modes 1..500 (default 3), contacts 1..64 (default 1): the CLI's --example options.)doc");
  cls.def_static("examples", &core::exampleNames, "The built-in example names.");
#define IMPACTKIT_MATRIX_PROPERTY(NAME, EXPR, DOC)                \
  cls.def_property_readonly(                                      \
      NAME,                                                       \
      [](py::object self) {                                       \
        const auto& s = *self.cast<const SystemHandle&>().system; \
        return readOnlyView(EXPR, self);                          \
      },                                                          \
      DOC)
  IMPACTKIT_MATRIX_PROPERTY("M", s.M(), "Mass matrix (f x f), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("C", s.C(), "Damping matrix (f x f), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("K", s.K(), "Stiffness matrix (f x f), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("W", s.W(), "Generalized force directions (f x m), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("g_r", s.g_r(), "Constant gap offset (m), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("G", s.delassus(),
                            "Delassus matrix G = W^T M^-1 W (eq. 19, m x m), read-only.");
  IMPACTKIT_MATRIX_PROPERTY("Minv_W", s.massInverseW(),
                            "M^-1 W (f x m) from the Cholesky factor of M, read-only.");
  IMPACTKIT_MATRIX_PROPERTY("restitution", s.impactLaw().restitution,
                            "Restitution coefficients (m), read-only.");
#undef IMPACTKIT_MATRIX_PROPERTY
  cls.def_property_readonly(
      "dofs", [](const SystemHandle& h) { return h.system->dofs(); }, "Degrees of freedom f.");
  cls.def_property_readonly(
      "contacts", [](const SystemHandle& h) { return h.system->contacts(); }, "Contacts m.");
  cls.def_property_readonly(
      "name", [](const SystemHandle& h) { return h.system->name(); }, "The system's name.");
  cls.def_property_readonly(
      "label", [](const SystemHandle& h) { return h.label; },
      "Its label in summaries: the example name, the file, 'System(...)'.");
  cls.def_property_readonly(
      "law", [](const SystemHandle& h) { return laws::toString(h.system->impactLaw().kind); },
      "The impact law: 'poisson' or 'newton'.");
  cls.def_property_readonly(
      "allow_undamped",
      [](const SystemHandle& h) { return h.system->description().allow_undamped; },
      "Whether a positive semi-definite C is permitted (Theorem 1 then does not apply).");
  // f(t) and r(t) as the constructor takes them: a list of {'amplitude', 'omega', 'phase'}.
  auto signalList = [](const core::HarmonicSignal& signal) {
    py::list terms;
    for (const auto& h : signal.terms()) {
      py::dict term;
      term["amplitude"] = toArray(h.amplitude);
      term["omega"] = h.omega;
      term["phase"] = h.phase;
      terms.append(term);
    }
    return terms;
  };
  cls.def_property_readonly(
      "forcing", [signalList](const SystemHandle& h) { return signalList(h.system->forcing()); },
      "f(t) as a list of harmonics {'amplitude', 'omega', 'phase'} (copies; [] for zero).");
  cls.def_property_readonly(
      "gap_offset",
      [signalList](const SystemHandle& h) { return signalList(h.system->gapOffset()); },
      "r(t), the rheonomic gap offset, as a list of harmonics (copies; [] for zero).");
  auto stateDict = [](const std::optional<core::InitialState>& s) -> py::object {
    if (!s) return py::none();
    py::dict d;
    d["q0"] = toArray(s->q0);
    d["u0"] = toArray(s->u0);
    return py::object(std::move(d));
  };
  cls.def_property_readonly(
      "master",
      [stateDict](const SystemHandle& h) { return stateDict(h.system->description().master); },
      "The master's initial state {'q0', 'u0'} (copies), or None.");
  cls.def_property_readonly(
      "slave",
      [stateDict](const SystemHandle& h) { return stateDict(h.system->description().slave); },
      "The slave's initial state {'q0', 'u0'} (copies), or None.");
  cls.def(
      "gap",
      [](const SystemHandle& h, py::handle q, double t) {
        return toArray(h.system->gap(vectorArg(q, "q", h.system->dofs()), t));
      },
      py::arg("q"), py::arg("t") = 0.0, "The gaps g = W^T q + g_r + r(t) (m).");
  cls.def(
      "to_yaml",
      [](const SystemHandle& h) { return core::formatSystemFile(h.system->description()); },
      "The system as a system file (every number in its shortest round-trip form: "
      "System.from_file reads back the same system).");
  cls.def("__repr__", [](const SystemHandle& h) {
    return fmt::format("impactkit.System('{}', dofs={}, contacts={}, law='{}')", h.label,
                       h.system->dofs(), h.system->contacts(),
                       laws::toString(h.system->impactLaw().kind));
  });
}

}  // namespace impactkit::python
