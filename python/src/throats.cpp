// The throat study of a bed (study::ThroatStudyRun): its throats as numpy columns, named and
// ordered as throats.csv's (io/throats_csv.hpp), its summary as `poresift throats --json` prints it
// (io::throat_study_summary_json), P_p(R) at any R, and its files (io::write_throat_study_outputs).
#include <chrono>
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

py::dict throat_columns(const study::ThroatStudyRun& run) {
  const throats::ThroatAnalysis& a = run.result().analysis;
  const bed::Bed& b = run.bed();
  const std::size_t n = a.throats.size();
  std::vector<std::int64_t> id1(n), id2(n), id3(n);
  std::vector<std::uint8_t> configuration(n), status(n), kind(n), in_contact(n);
  std::vector<double> radius(n), size_ratio(n), cx(n), cy(n), cz(n);
  for (std::size_t k = 0; k < n; ++k) {
    const throats::Throat& t = a.throats[k];
    id1[k] = b.id[t.sphere[0]];
    id2[k] = b.id[t.sphere[1]];
    id3[k] = b.id[t.sphere[2]];
    configuration[k] = static_cast<std::uint8_t>(t.configuration);
    status[k] = static_cast<std::uint8_t>(t.status);
    kind[k] = static_cast<std::uint8_t>(t.kind);
    in_contact[k] = t.in_contact ? 1 : 0;
    radius[k] = t.radius_m;
    size_ratio[k] = throats::size_ratio(t, a.reference_diameter_m);
    cx[k] = t.center.x;
    cy[k] = t.center.y;
    cz[k] = t.center.z;
  }
  py::dict c;
  c["sphere_id_1"] = to_numpy(std::move(id1));
  c["sphere_id_2"] = to_numpy(std::move(id2));
  c["sphere_id_3"] = to_numpy(std::move(id3));
  c["configuration"] = to_numpy(std::move(configuration));
  c["status"] = to_numpy(std::move(status));
  c["kind"] = to_numpy(std::move(kind));
  c["in_contact"] = to_numpy(std::move(in_contact));
  c["radius_m"] = to_numpy(std::move(radius));
  c["R_throat"] = to_numpy(std::move(size_ratio));
  c["center_x"] = to_numpy(std::move(cx));
  c["center_y"] = to_numpy(std::move(cy));
  c["center_z"] = to_numpy(std::move(cz));
  return c;
}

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
    study::ThroatStudyRun run(b, {});
    run.run();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  m.attr("CONFIGURATIONS") = names_of(std::array{throats::Configuration::LLL, throats::Configuration::SLL,
                                                 throats::Configuration::SSL, throats::Configuration::SSS});
  m.attr("CONSTRICTION_KINDS") =
      names_of(std::array{ConstrictionKind::apollonius, ConstrictionKind::edge, ConstrictionKind::clipped});

  py::class_<study::ThroatStudyRun>(m, "ThroatStudyRun", "The throat study of one bed (study::ThroatStudyRun).")
      .def(py::init([](const bed::Bed& b, const std::string& tessellation, double exclude_bottom, double exclude_top,
                       double contact_tolerance, std::optional<double> reference_diameter) {
             study::ThroatStudyOptions o;
             o.analysis.tessellation = enum_value(throats::kTessellationNames, tessellation, "tessellation");
             o.analysis.exclude_bottom_D = exclude_bottom;
             o.analysis.exclude_top_D = exclude_top;
             o.analysis.contact_tolerance_D = contact_tolerance;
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
           py::arg("exclude_top") = 2.0, py::arg("contact_tolerance") = 1e-4, py::arg("reference_diameter") = py::none())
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
      .def("columns", [](study::ThroatStudyRun& r) { return throat_columns(finished(r)); })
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
