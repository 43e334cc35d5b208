// The closed forms of Sections 2 and 3 of the paper, vectorised over numpy arrays (py::vectorize:
// the loop is C++, broadcasting as numpy does), and the general triad throat over arrays of triads.
#include <cmath>

#include <fmt/format.h>

#include "common.hpp"
#include "poresift/contact/hertz_thresholds.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/geometry/triad.hpp"

namespace poresift::python {
namespace {

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

thresholds::ExtremeTriad triad_of(const std::string& name) {
  for (const auto t : thresholds::kExtremeTriads)
    if (thresholds::to_string(t) == name) return t;
  raise_input_error("triad: '" + name + "'; allowed: SSS, LLL, SLL, SSL");
}

// The CLI's ranges (poresift threshold --help), refused with the argument's name.
double in_range(double x, const char* what, double lo, double hi, bool lo_closed) {
  if (!((lo_closed ? x >= lo : x > lo) && x < hi))
    throw std::invalid_argument(fmt::format("{}: {} is outside {}{}, {})", what, x, lo_closed ? "[" : "(", lo, hi));
  return x;
}
double positive(double x, const char* what) {
  if (!(x > 0.0) || !std::isfinite(x)) throw std::invalid_argument(fmt::format("{}: {} must be finite and > 0", what, x));
  return x;
}
double nonnegative(double x, const char* what) {
  if (!(x >= 0.0) || !std::isfinite(x)) throw std::invalid_argument(fmt::format("{}: {} must be finite and >= 0", what, x));
  return x;
}
contact::ElasticMaterial elastic(double youngs_pa, double poisson) {
  return {positive(youngs_pa, "E"), in_range(poisson, "nu", -1.0, 0.5, false)};
}

// The triads' array shapes: (3, 3) and (3,) for one triad, (M, 3, 3) and (M, 3) for M.
std::size_t triad_count(const CArray& centers, const CArray& radii) {
  const bool one = centers.ndim() == 2 && radii.ndim() == 1;
  const bool many = centers.ndim() == 3 && radii.ndim() == 2;
  if ((!one && !many) || centers.shape(centers.ndim() - 1) != 3 || centers.shape(centers.ndim() - 2) != 3 ||
      radii.shape(radii.ndim() - 1) != 3 || (many && centers.shape(0) != radii.shape(0)))
    raise_input_error("triad_throat: centers must be (M, 3, 3) and radii (M, 3) (or (3, 3) and (3,) for one triad)");
  return many ? static_cast<std::size_t>(centers.shape(0)) : 1;
}

py::dict triad_throats(const CArray& centers, const CArray& radii) {
  const std::size_t n = triad_count(centers, radii);
  std::vector<double> radius(n), signed_radius(n);
  std::vector<Vec3> center(n);
  std::vector<std::uint8_t> status(n), inside(n);
  {
    py::gil_scoped_release no_gil;
    const double* c = centers.data();
    const double* r = radii.data();
    for (std::size_t t = 0; t < n; ++t) {
      const double* ct = c + 9 * t;
      const double* rt = r + 3 * t;
      const TriadThroat th = triad_throat({{ct[0], ct[1], ct[2]}, rt[0]}, {{ct[3], ct[4], ct[5]}, rt[1]},
                                          {{ct[6], ct[7], ct[8]}, rt[2]});
      radius[t] = th.radius;
      signed_radius[t] = th.signed_radius;
      center[t] = th.center;
      status[t] = static_cast<std::uint8_t>(th.status);
      inside[t] = th.inside ? 1 : 0;
    }
  }
  py::dict out;
  const bool one = centers.ndim() == 2;
  py::array_t<double> a_radius = to_numpy(std::move(radius)), a_signed = to_numpy(std::move(signed_radius));
  py::array_t<double> a_center = to_numpy(std::move(center));
  py::array_t<std::uint8_t> a_status = to_numpy(std::move(status));
  py::array a_inside = to_numpy(std::move(inside)).attr("astype")("bool");
  if (one) {
    out["radius"] = a_radius.attr("item")(0);
    out["signed_radius"] = a_signed.attr("item")(0);
    out["center"] = a_center.attr("reshape")(3);
    out["status"] = py::str(std::string(to_string(static_cast<ThroatStatus>(a_status.at(0)))));
    out["inside"] = a_inside.attr("item")(0);
  } else {
    out["radius"] = a_radius;
    out["signed_radius"] = a_signed;
    out["center"] = a_center;
    out["status"] = a_status;
    out["inside"] = a_inside;
  }
  return out;
}

}  // namespace

void bind_closed_forms(py::module_& m) {
  m.attr("RT0") = thresholds::kRt0;
  m.attr("SEALING_OVERLAP") = thresholds::kSealingOverlap;
  m.attr("THROAT_STATUS") = py::make_tuple(std::string(to_string(ThroatStatus::open)),
                                           std::string(to_string(ThroatStatus::sealed)),
                                           std::string(to_string(ThroatStatus::degenerate)));
  m.def(
      "threshold_w",
      [](py::object w, py::object overlap, const std::string& triad) {
        const thresholds::ExtremeTriad t = triad_of(triad);
        return py::vectorize([t](double wi, double oi) {
          return thresholds::rt_extreme(t, in_range(wi, "w", 0.0, 1.0, true), in_range(oi, "overlap", -1.0, 1.0, false));
        })(w, overlap);
      },
      "R_t = D/d_p of an extreme triad of a size distribution of half-width w in [0, 1) (diameters (1-w)D to "
      "(1+w)D): SSS (the narrowest), LLL, SLL or SSL, every pair overlapping by `overlap` D (delta/D; "
      "`poresift threshold --w W [--overlap X]`). Vectorised over w and overlap.",
      py::arg("w"), py::arg("overlap") = 0.0, py::arg("triad") = "SSS");
  m.def(
      "threshold_w_paper",
      [](py::object w, const std::string& triad) {
        const thresholds::ExtremeTriad t = triad_of(triad);
        return py::vectorize(
            [t](double wi) { return thresholds::rt_extreme_closed_form(t, in_range(wi, "w", 0.0, 1.0, true)); })(w);
      },
      "The paper's own Eqs. 1 (SSS), 2 (LLL), 4 (SLL) and 5 (SSL), touching spheres: threshold_w(w, 0, triad) to "
      "round-off.",
      py::arg("w"), py::arg("triad") = "SSS");
  m.def("threshold_overlap", py::vectorize([](double o) { return thresholds::rt_of_overlap(in_range(o, "overlap", -1.0, 1.0, false)); }),
        "Eq. 7: R_t = sqrt(3) / ((2 - sqrt(3)) - 2 delta/D) of identical spheres overlapping by `overlap` = "
        "delta/D (negative: a gap); inf once sealed (poresift threshold --overlap X).",
        py::arg("overlap"));
  m.def("throat_diameter_overlap",
        py::vectorize([](double o) { return thresholds::throat_diameter_over_D(in_range(o, "overlap", -1.0, 1.0, false)); }),
        "Eq. 6: the throat diameter d_p/D of identical spheres overlapping by delta/D (negative past sealing).",
        py::arg("overlap"));
  m.def("overlap_for_rt", py::vectorize([](double rt) { return thresholds::overlap_for_rt(positive(rt, "rt")); }), "The overlap delta/D at which R_t reaches rt (Eq. 7 inverted): the largest overlap that keeps R_t <= rt.",
        py::arg("rt"));
  m.def("threshold_force", py::vectorize([](double f, double e, double nu, double d) {
          return thresholds::rt_of_force(nonnegative(f, "F"), elastic(e, nu), positive(d, "D"));
        }),
        "R_t of identical spheres of diameter D [m], Young's modulus E [Pa] and Poisson's ratio nu pressed together "
        "by a pair force F [N]: Hertz's overlap (Eqs. 8-10), then Eq. 7 (poresift threshold --force F --youngs E).",
        py::arg("F"), py::arg("E"), py::arg("nu") = 0.3, py::arg("D") = 0.004);
  m.def("overlap_from_force", py::vectorize([](double f, double e, double nu, double d) {
          return thresholds::overlap_over_D_from_force(nonnegative(f, "F"), elastic(e, nu), positive(d, "D"));
        }),
        "Hertz's overlap delta/D of identical spheres (D [m], E [Pa], nu) under a pair force F [N].",
        py::arg("F"), py::arg("E"), py::arg("nu") = 0.3, py::arg("D") = 0.004);
  m.def("force_for_rt", py::vectorize([](double rt, double e, double nu, double d) {
          return thresholds::force_for_rt(positive(rt, "rt"), elastic(e, nu), positive(d, "D"));
        }),
        "The pair force F [N] at which R_t reaches rt (NaN below R_t0: no compressive force widens a throat).",
        py::arg("rt"), py::arg("E"), py::arg("nu") = 0.3, py::arg("D") = 0.004);
  m.def("triad_throat", &triad_throats,
        "The throats of triads: centers (M, 3, 3) [m], radii (M, 3) [m] (or (3, 3) and (3,)); status as codes into "
        "THROAT_STATUS (poresift.triad_throat gives names).",
        py::arg("centers"), py::arg("radii"));
  m.def(
      "triad_threshold",
      [](const CArray& radii, const CArray& overlaps, double reference_diameter) -> py::object {
        if (radii.ndim() < 1 || radii.shape(radii.ndim() - 1) != 3 || overlaps.ndim() != radii.ndim() ||
            overlaps.shape(overlaps.ndim() - 1) != 3 || (radii.ndim() == 2 && radii.shape(0) != overlaps.shape(0)) ||
            radii.ndim() > 2)
          raise_input_error("triad_threshold: radii and overlaps must both be (3,) or both (M, 3)");
        if (!(reference_diameter > 0.0)) raise_input_error("triad_threshold: reference_diameter must be > 0 m");
        const std::size_t n = radii.ndim() == 2 ? static_cast<std::size_t>(radii.shape(0)) : 1;
        std::vector<double> rt(n);
        {
          py::gil_scoped_release no_gil;
          for (std::size_t t = 0; t < n; ++t) {
            const double* r = radii.data() + 3 * t;
            const double* o = overlaps.data() + 3 * t;
            rt[t] = thresholds::rt_of_triad({{r[0], r[1], r[2]}, o[0], o[1], o[2]}, reference_diameter);
          }
        }
        if (radii.ndim() == 1) return py::float_(rt[0]);
        return to_numpy(std::move(rt));
      },
      "R_t = D/d_p of any triads: radii (M, 3) [m], pair overlaps (M, 3) [m] in the order 12, 13, 23 (negative: "
      "gaps), D = reference_diameter [m]; inf when sealed, NaN when degenerate (poresift threshold --radii --overlaps).",
      py::arg("radii"), py::arg("overlaps"), py::arg("reference_diameter"));
}

}  // namespace poresift::python
