/// \file
/// \brief The Python exceptions of impactkit and the translation of every C++ exception into
/// one of them (docs/python.md, "Errors"), as the CLI maps them to exit codes
/// (cli/error_report.cpp): bad input -> InputError, numerical failure -> NumericalError, I/O ->
/// IoError, out of memory -> MemoryError; nothing escapes as a crash.

#include <filesystem>
#include <ios>
#include <new>
#include <stdexcept>

#include "bindings.hpp"
#include "field_flags.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::python {

namespace {

/// The module's exception types, created once by bindErrors. They are the Python module's own
/// objects (as pybind11's py::exception<T> keeps them), leaked on purpose: an exception type
/// must outlive every exception that refers to it.
struct ErrorTypes {
  PyObject* input = nullptr;
  PyObject* numerical = nullptr;
  PyObject* io = nullptr;
};

ErrorTypes& errorTypes() {
  static ErrorTypes types;
  return types;
}

PyObject* newType(py::module_& m, const char* name, PyObject* base, const char* doc) {
  const std::string qualified = std::string("impactkit.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.add_object(name, py::handle(type));  // the module holds a reference too
  return type;
}

/// Raises `type(message)` with .field = field.
void raiseInput(const std::string& field, const std::string& message) {
  PyObject* type = errorTypes().input;
  py::object exc =
      py::reinterpret_steal<py::object>(PyObject_CallFunction(type, "s", message.c_str()));
  if (!exc) return;  // the call failed: its own error is set
  exc.attr("field") = py::str(field);
  PyErr_SetObject(type, exc.ptr());
}

void raise(PyObject* type, const char* message) {
  PyErr_SetString(type, message);
}

}  // namespace

std::string keywordForField(std::string_view function, std::string_view field) {
  std::string flags = cli::flagForField(function, field);
  if (flags.empty()) flags = std::string(field);
  std::string out;
  out.reserve(flags.size());
  std::size_t part = 0;  // where the current part starts in out
  // A flag that is a Python keyword has a trailing underscore as a keyword argument (--from:
  // from_, as bifurcation and continuation take it).
  auto endPart = [&] {
    if (out.compare(part, std::string::npos, "from") == 0) out += '_';
  };
  for (std::size_t i = 0; i < flags.size(); ++i) {
    // "--slave-q0" -> "slave_q0"; ", " between parts stays.
    if (flags[i] == '-' && (i == 0 || flags[i - 1] == '-' || flags[i - 1] == ' ')) continue;
    if (flags[i] == ',') endPart();
    out += flags[i] == '-' ? '_' : flags[i];
    if (flags[i] == ' ') part = out.size();
  }
  endPart();
  return out;
}

void rethrowWithKeywords(std::string_view function) {
  try {
    throw;
  } catch (const laws::InputError& e) {
    if (e.field().empty()) throw;
    std::string message = e.message();
    if (dynamic_cast<const analysis::RunTooLarge*>(&e) != nullptr)
      message += "; force=True runs it anyway";
    throw KeywordError(keywordForField(function, e.field()), message);
  }
}

void bindErrors(py::module_& m) {
  ErrorTypes& types = errorTypes();
  types.input = newType(m, "InputError", PyExc_ValueError,
                        "Bad input: an argument, a system file, an event log. .field names the "
                        "keyword (or the system's field, e.g. 'K', 'slave.q0'); empty when a file "
                        "and line lead the message.");
  types.numerical =
      newType(m, "NumericalError", PyExc_RuntimeError,
              "A computation failed on valid input: an LCP, CVODE, a run that "
              "cannot continue (the message names the time and the last good state).");
  types.io = newType(m, "IoError", PyExc_OSError,
                     "An output directory or file that cannot be created, cleared or written; "
                     "gnuplot missing or failing (the data files are complete).");
  py::register_exception_translator([](std::exception_ptr p) {
    const ErrorTypes& t = errorTypes();
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::error_already_set&) {
      throw;  // a Python exception (KeyboardInterrupt, a callback's error) stays itself
    } catch (const py::builtin_exception&) {
      throw;  // pybind11's own (TypeError from a cast, ...)
    } catch (const KeywordError& e) {
      raiseInput(e.field(), e.what());
    } catch (const laws::InputError& e) {
      raiseInput(e.field(), e.what());
    } catch (const std::invalid_argument& e) {
      raiseInput("", e.what());
    } catch (const laws::NumericalError& e) {
      raise(t.numerical, e.what());
    } catch (const core::IoError& e) {
      raise(t.io, e.what());
    } catch (const analysis::GnuplotError& e) {
      raise(t.io, (std::string("figure failure: ") + e.what()).c_str());
    } catch (const std::filesystem::filesystem_error& e) {
      raise(t.io, e.what());
    } catch (const std::ios_base::failure& e) {
      raise(t.io, e.what());
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "impactkit: out of memory");
    } catch (const std::exception& e) {
      raise(t.numerical, e.what());
    }
  });
}

}  // namespace impactkit::python
