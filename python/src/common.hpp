#pragma once
// What every part of the binding shares: numpy arrays out of the library's vectors without a copy,
// enum names from the library's tables, the InputError type, and the driver that runs a library
// run with the GIL released while the interpreter still sees Ctrl-C and draws progress.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "poresift/geometry/vec3.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/run/control.hpp"
#include "poresift/run/enum_names.hpp"

namespace poresift::python {

namespace py = pybind11;

// poresift.InputError (a ValueError): what the CLI reports with exit status 2.
py::object input_error_type();
[[noreturn]] void raise_input_error(const std::string& message);

// The array owns the vector (moved, not copied): Python frees it with the array.
template <class T>
py::array_t<T> to_numpy(std::vector<T>&& values) {
  auto* heap = new std::vector<T>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({static_cast<py::ssize_t>(heap->size())}, heap->data(), owner);
}
// A vector of Vec3 as an N x 3 array of float64 (Vec3 is three doubles, no padding).
py::array_t<double> to_numpy(std::vector<Vec3>&& values);
// A read-only view of a vector that `owner` keeps alive (a Bed's own arrays).
template <class T>
py::array_t<T> view(const std::vector<T>& values, py::handle owner) {
  py::array_t<T> a({static_cast<py::ssize_t>(values.size())}, {static_cast<py::ssize_t>(sizeof(T))}, values.data(),
                   owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}
py::array_t<double> view(const std::vector<Vec3>& values, py::handle owner);

// An N x 3 float64 array (or a sequence that converts) as Vec3s; `what` names the argument.
std::vector<Vec3> vec3s(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, std::string_view what);
std::vector<double> doubles(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, std::string_view what);

// The value of `name` in an enum's table; InputError "what: 'x'; allowed: a, b, c" otherwise.
template <class E, std::size_t N>
E enum_value(const std::array<run::NamedValue<E>, N>& table, const std::string& name, std::string_view what) {
  if (const auto v = run::parse_name(table, name)) return *v;
  raise_input_error(std::string(what) + ": '" + name + "'; allowed: " + run::allowed_names(table));
}

// A library run's run(progress, stop) as Python calls it.
//
// The run goes to a worker thread and the calling thread gives up the GIL while it waits, so other
// Python threads go on. Every 50 ms the caller takes the GIL back to pass the latest progress to
// `progress` (a callable (fraction, detail), or None) and to let Python's signal handlers run
// (PyErr_CheckSignals): a KeyboardInterrupt, or an exception the callback raised, asks the run to
// stop; when it has stopped at the end of its step (its state whole, ready for a checkpoint), that
// exception is raised in the caller. A library exception (std::invalid_argument, io::InputError)
// becomes poresift.InputError; others what pybind11 makes of them.
using RunBody = std::function<run::Outcome(const run::ProgressCallback&, const run::StopToken&)>;
run::Outcome drive(const RunBody& body, const py::object& progress);

// poresift.InputError from a library refusal: io::InputError (a file's problem: the error gets its
// `file` and `line`) or std::invalid_argument; `what` (the argument's name) prefixes the message.
[[noreturn]] void raise_input_error(const io::InputError& e, std::string_view what);
[[noreturn]] void raise_input_error(const std::invalid_argument& e, std::string_view what);

// Calls f(), turning the library's refusals into poresift.InputError.
template <class F>
decltype(auto) refusing(std::string_view what, F&& f) {
  try {
    return f();
  } catch (const io::InputError& e) {
    raise_input_error(e, what);
  } catch (const std::invalid_argument& e) {
    raise_input_error(e, what);
  }
}

void bind_closed_forms(py::module_& m);
void bind_beds(py::module_& m);
void bind_throats(py::module_& m);
void bind_runs(py::module_& m);

}  // namespace poresift::python
