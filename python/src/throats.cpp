// The throat study of a bed (study::ThroatStudyRun): its throats as numpy columns, named and
// ordered as throats.csv's (io/throats_csv.hpp), its summary as `poresift throats --json` prints it
// (io::throat_study_summary_json), P_p(R) at any R, and its files (io::write_throat_study_outputs).
#include <chrono>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "common.hpp"
#include "poresift/io/throat_study_output.hpp"
#include "poresift/study/throat_study.hpp"

namespace poresift::python {
namespace {

// The categorical columns come as small codes with their names, which the Python side turns
// into string arrays in one numpy indexing step (no Python string per throat).
template <class E, std::size_t N>
py::tuple names_of(const std::array<E, N>& values) {
  py::list names;
  for (const E v : values) names.append(std::string(to_string(v)));
  return py::tuple(names);
}

// throats.csv's columns in its order, each filled from the study's throats in one pass over them,
// straight into the numpy array that Python will own (no intermediate vector). Built one at a time,
// when asked for: a user who reads two columns of 10^5 throats does not pay for twelve.
template <class T, class F>
py::array column_of(const std::vector<throats::Throat>& ts, F&& f) {
  py::array_t<T> a(static_cast<py::ssize_t>(ts.size()));
  T* out = a.mutable_data();
  for (std::size_t k = 0; k < ts.size(); ++k) out[k] = static_cast<T>(f(ts[k]));
  return a;
}

using ColumnMaker = py::array (*)(const study::ThroatStudyRun&);
template <std::size_t I>
py::array sphere_id(const study::ThroatStudyRun& r) {
  const auto& id = r.bed().id;
  return column_of<std::int64_t>(r.result().analysis.throats, [&](const throats::Throat& t) { return id[t.sphere[I]]; });
}
#define PORESIFT_COLUMN(T, EXPR) \
  [](const study::ThroatStudyRun& r) { \
    const double D = r.result().analysis.reference_diameter_m; \
    (void)D; \
    return column_of<T>(r.result().analysis.throats, [D](const throats::Throat& t) { return EXPR; }); \
  }
// Written out by hand (a macro for the lambdas' common frame) because pybind11 has no view of a
// vector of structs as columns; the names and order are io/throats_csv.hpp's.
const std::array<std::pair<const char*, ColumnMaker>, 12> kThroatColumns{{
    {"sphere_id_1", &sphere_id<0>},
    {"sphere_id_2", &sphere_id<1>},
    {"sphere_id_3", &sphere_id<2>},
    {"configuration", PORESIFT_COLUMN(std::uint8_t, static_cast<std::uint8_t>(t.configuration))},
    {"status", PORESIFT_COLUMN(std::uint8_t, static_cast<std::uint8_t>(t.status))},
    {"kind", PORESIFT_COLUMN(std::uint8_t, static_cast<std::uint8_t>(t.kind))},
    {"in_contact", PORESIFT_COLUMN(bool, t.in_contact)},
    {"radius_m", PORESIFT_COLUMN(double, t.radius_m)},
    {"R_throat", PORESIFT_COLUMN(double, throats::size_ratio(t, D))},
    {"center_x", PORESIFT_COLUMN(double, t.center.x)},
    {"center_y", PORESIFT_COLUMN(double, t.center.y)},
    {"center_z", PORESIFT_COLUMN(double, t.center.z)},
}};
#undef PORESIFT_COLUMN

py::dict table_dict(const study::Table& t) {
  py::dict d;
  for (std::size_t col = 0; col < t.columns.size(); ++col) {
    std::vector<double> v(t.rows.size());
    for (std::size_t r = 0; r < t.rows.size(); ++r) v[r] = t.rows[r][col];
    d[py::str(t.columns[col])] = to_numpy(std::move(v));
  }
  return d;
}

study::ThroatStudyRun& finished(study::ThroatStudyRun& run) {
  if (!run.finished()) throw std::invalid_argument("the throat study has not run");
  return run;
}

}  // namespace

void bind_throats(py::module_& m) {
  // bench/bench_python_overhead.py: the same study called from C++ alone (no arrays, no Python),
  // timed in C++, against which the Python call's overhead is measured.
  m.def("_cpp_throat_study_wall", [](const bed::Bed& b) {
    py::gil_scoped_release no_gil;
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    study::ThroatStudyRun run(b, {});
    run.run();
    // (wall, CPU of the process): the CPU time is the steadier on a shared machine.
    return std::pair{std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                     static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
  });
  m.attr("CONFIGURATIONS") = names_of(std::array{throats::Configuration::LLL, throats::Configuration::SLL,
                                                 throats::Configuration::SSL, throats::Configuration::SSS});
  m.attr("CONSTRICTION_KINDS") =
      names_of(std::array{ConstrictionKind::apollonius, ConstrictionKind::edge, ConstrictionKind::clipped});

  py::class_<study::ThroatStudyRun>(m, "ThroatStudyRun", "The throat study of one bed (study::ThroatStudyRun).")
      .def(py::init([](const bed::Bed& b, const std::string& tessellation, double exclude_bottom, double exclude_top,
                       double contact_tolerance, std::optional<double> reference_diameter, int threads, int slabs,
                       double memory_limit) {
             study::ThroatStudyOptions o;
             o.analysis.tessellation = enum_value(throats::kTessellationNames, tessellation, "tessellation");
             o.analysis.exclude_bottom_D = exclude_bottom;
             o.analysis.exclude_top_D = exclude_top;
             o.analysis.contact_tolerance_D = contact_tolerance;
             if (threads < 0) raise_input_error(fmt::format("threads: 0 (every core) or more, got {}", threads));
             if (slabs < 1) raise_input_error(fmt::format("slabs: at least 1, got {}", slabs));
             if (!(memory_limit >= 0.0) || !std::isfinite(memory_limit)) raise_input_error("memory_limit: GiB, finite and >= 0");
             o.analysis.threads = threads;
             o.analysis.slabs = slabs;
             o.analysis.memory_limit_gib = memory_limit;
             bed::Bed copy = b;
             if (reference_diameter) {
               if (!(*reference_diameter > 0.0)) raise_input_error("reference_diameter: expected D > 0 m");
               copy.reference_diameter_m = *reference_diameter;
             }
             for (const auto& [what, v] : {std::pair{"exclude_bottom", exclude_bottom}, std::pair{"exclude_top", exclude_top},
                                           std::pair{"contact_tolerance", contact_tolerance}})
               if (!(v >= 0.0) || !std::isfinite(v)) raise_input_error(fmt::format("{}: {} must be finite and >= 0", what, v));
             return refusing("bed", [&] { return study::ThroatStudyRun(std::move(copy), o); });
           }),
           py::arg("bed"), py::arg("tessellation") = "weighted", py::arg("exclude_bottom") = 2.0,
           py::arg("exclude_top") = 2.0, py::arg("contact_tolerance") = 1e-4, py::arg("reference_diameter") = py::none(),
           py::arg("threads") = 0, py::arg("slabs") = 1, py::arg("memory_limit") = 0.0)
      .def(
          "run",
          [](study::ThroatStudyRun& run, py::object progress) {
            const run::Outcome o = drive([&](const run::ProgressCallback& p, const run::StopToken& s) { return run.run(p, s); },
                                         progress);
            return o == run::Outcome::finished ? "finished" : "stopped";
          },
          py::arg("progress") = py::none())
      .def_property_readonly("finished", &study::ThroatStudyRun::finished)
      .def_property_readonly("bed", [](const study::ThroatStudyRun& r) { return r.bed(); })
      .def_property_readonly_static("column_names",
                                    [](py::object) {
                                      py::list names;
                                      for (const auto& [name, make] : kThroatColumns) names.append(name);
                                      return py::tuple(names);
                                    })
      .def("column",
           [](study::ThroatStudyRun& r, const std::string& name) {
             for (const auto& [n, make] : kThroatColumns)
               if (name == n) return make(finished(r));
             raise_input_error("column: '" + name + "' is not a column of throats.csv");
           })
      .def(
          "summary_json",
          [](study::ThroatStudyRun& r, std::vector<double> report_R, std::string bed_label) {
            return io::throat_study_summary_json(finished(r), {std::move(bed_label), std::move(report_R)}, -1);
          },
          py::arg("R") = std::vector<double>{}, py::arg("bed_label") = "")
      .def(
          "write",
          [](study::ThroatStudyRun& r, const std::filesystem::path& dir, std::vector<double> report_R, std::string bed_label) {
            finished(r);
            py::gil_scoped_release no_gil;
            std::filesystem::create_directories(dir);
            io::write_throat_study_outputs(dir, r, {std::move(bed_label), std::move(report_R)});
          },
          py::arg("out"), py::arg("R") = std::vector<double>{}, py::arg("bed_label") = "")
      .def("passing_probability",
           [](study::ThroatStudyRun& r, py::object R) {
             const study::ThroatStudy& s = finished(r).result();
             return py::vectorize([&s](double x) { return s.Pp_at(x); })(std::move(R));
           },
           py::arg("R"))
      .def("tables", [](study::ThroatStudyRun& r) {
        const study::ThroatStudy& s = finished(r).result();
        py::dict d;
        d["passing_probability"] = table_dict(study::passing_probability_table(s));
        d["overlap_pdf"] = table_dict(study::overlap_pdf_table(s));
        d["throat_size_cdf"] = table_dict(study::throat_size_cdf_table(s));
        return d;
      })
      .def("overlaps", [](study::ThroatStudyRun& r) {
        std::vector<double> o = finished(r).result().overlaps_over_D;
        return to_numpy(std::move(o));
      });
}

}  // namespace poresift::python
