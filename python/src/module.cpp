// The native half of the poresift Python package (python/poresift/__init__.py is the other): the
// library's closed forms, beds, throat study and runs, with numpy arrays in and out.
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "common.hpp"

namespace poresift::python {

namespace {
PyObject* g_input_error = nullptr;  // created once by the module's init; never freed (a type)
}

py::object input_error_type() { return py::reinterpret_borrow<py::object>(g_input_error); }

namespace {
// Sets the Python error (for the exception translator, which must not throw).
void set_input_error(const std::string& message, py::object file, py::object line) {
  py::object error = input_error_type()(message);
  error.attr("file") = std::move(file);
  error.attr("line") = std::move(line);
  PyErr_SetObject(g_input_error, error.ptr());
}
void set_input_error(const poresift::io::InputError& e, std::string_view what);
[[noreturn]] void raise_with(const std::string& message, py::object file, py::object line) {
  set_input_error(message, std::move(file), std::move(line));
  throw py::error_already_set();
}
std::string prefixed(std::string_view what, const char* message) {
  return what.empty() ? std::string(message) : std::string(what) + ": " + message;
}
}  // namespace

void raise_input_error(const std::string& message) { raise_with(message, py::none(), py::none()); }
namespace {
void set_input_error(const io::InputError& e, std::string_view what) {
  set_input_error(prefixed(what, e.what()), py::str(e.file.string()), e.line > 0 ? py::object(py::int_(e.line)) : py::none());
}
}  // namespace
void raise_input_error(const io::InputError& e, std::string_view what) {
  set_input_error(e, what);
  throw py::error_already_set();
}
void raise_input_error(const std::invalid_argument& e, std::string_view what) {
  raise_with(prefixed(what, e.what()), py::none(), py::none());
}

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles for the N x 3 views");

py::array_t<double> to_numpy(std::vector<Vec3>&& values) {
  auto* heap = new std::vector<Vec3>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<Vec3>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(heap->size()), py::ssize_t{3}},
                             reinterpret_cast<const double*>(heap->data()), owner);
}

py::array_t<double> view(const std::vector<Vec3>& values, py::handle owner) {
  py::array_t<double> a({static_cast<py::ssize_t>(values.size()), py::ssize_t{3}},
                        {static_cast<py::ssize_t>(sizeof(Vec3)), static_cast<py::ssize_t>(sizeof(double))},
                        reinterpret_cast<const double*>(values.data()), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

std::vector<Vec3> vec3s(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, std::string_view what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    raise_input_error(std::string(what) + ": expected an N x 3 array, got shape " + std::string(py::str(py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))))));
  std::vector<Vec3> out(static_cast<std::size_t>(a.shape(0)));
  const double* d = a.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return out;
}

std::vector<double> doubles(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, std::string_view what) {
  if (a.ndim() != 1) raise_input_error(std::string(what) + ": expected a 1-dimensional array");
  return {a.data(), a.data() + a.shape(0)};
}

run::Outcome drive(const RunBody& body, const py::object& progress) {
  std::mutex mu;
  std::condition_variable woken;
  bool done = false;
  std::optional<run::Progress> latest;
  std::exception_ptr failure;
  run::Outcome outcome = run::Outcome::finished;
  std::atomic<int> stop{0};
  const run::ProgressCallback report = [&](const run::Progress& p) {
    std::lock_guard lock(mu);
    latest = p;
  };
  std::optional<py::error_already_set> python_error;
  std::thread worker;
  {
    py::gil_scoped_release no_gil;
    worker = std::thread([&] {
      try {
        outcome = body(report, run::StopToken(&stop));
      } catch (...) {
        failure = std::current_exception();
      }
      {
        std::lock_guard lock(mu);
        done = true;
      }
      woken.notify_all();
    });
  }
  for (bool finished = false; !finished;) {
    std::optional<run::Progress> p;
    {
      py::gil_scoped_release no_gil;
      std::unique_lock lock(mu);
      woken.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; });
      finished = done;
      p.swap(latest);
    }
    if (python_error) continue;  // stopping: wait for the run, report nothing more
    try {
      if (p && !progress.is_none()) progress(p->fraction, p->detail);
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    } catch (py::error_already_set& e) {
      python_error.emplace(std::move(e));
      stop.store(1);
    }
  }
  {
    py::gil_scoped_release no_gil;
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);  // the run's own failure comes first
  if (python_error) throw std::move(*python_error);
  return outcome;
}

}  // namespace poresift::python

PYBIND11_MODULE(_poresift, m) {
  namespace py = pybind11;
  using namespace poresift::python;
  m.doc() = "poresift's native module: use the package `poresift`, which wraps it.";
  m.attr("__version__") = PORESIFT_VERSION;
  g_input_error = PyErr_NewExceptionWithDoc(
      "poresift.InputError",
      "Bad input: the message says what is wrong, where (file and line for files: the `file` and `line` attributes) "
      "and what is allowed; the CLI prints the same and exits with status 2.",
      PyExc_ValueError, nullptr);
  m.attr("InputError") = py::handle(g_input_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const poresift::io::InputError& e) {
      set_input_error(e, "");
    } catch (const std::invalid_argument& e) {
      set_input_error(e.what(), py::none(), py::none());
    }
  });
  bind_closed_forms(m);
  bind_beds(m);
  bind_throats(m);
  bind_runs(m);
}
