#include "poresift/geometry/thresholds.hpp"

#include <cmath>
#include <limits>

namespace poresift::thresholds {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double rt_from_throat(const PlanarThroat& throat, double reference_diameter) noexcept {
  switch (throat.status) {
    case ThroatStatus::open: return reference_diameter / (2.0 * throat.signed_radius);
    case ThroatStatus::sealed: return kInf;
    case ThroatStatus::degenerate: return kNaN;
  }
  return kNaN;
}
}  // namespace

std::string_view to_string(ExtremeTriad triad) noexcept {
  switch (triad) {
    case ExtremeTriad::SSS: return "SSS";
    case ExtremeTriad::LLL: return "LLL";
    case ExtremeTriad::SLL: return "SLL";
    case ExtremeTriad::SSL: return "SSL";
  }
  return "SSS";
}

std::array<double, 3> diameters_over_D(ExtremeTriad triad, double w) noexcept {
  const double s = 1.0 - w;
  const double l = 1.0 + w;
  switch (triad) {
    case ExtremeTriad::SSS: return {s, s, s};
    case ExtremeTriad::LLL: return {l, l, l};
    case ExtremeTriad::SLL: return {s, l, l};
    case ExtremeTriad::SSL: return {s, s, l};
  }
  return {s, s, s};
}

double rt_extreme_closed_form(ExtremeTriad triad, double w) noexcept {
  switch (triad) {
    case ExtremeTriad::SSS: return kRt0 / (1.0 - w);  // Eq. 1
    case ExtremeTriad::LLL: return kRt0 / (1.0 + w);  // Eq. 2
    case ExtremeTriad::SLL:                           // Eq. 4
      return (2.0 * w / (1.0 - w) + std::sqrt((3.0 + w) / (1.0 - w))) / (2.0 - std::sqrt((3.0 + w) * (1.0 - w)));
    case ExtremeTriad::SSL:  // Eq. 5
      return (-2.0 * w / (1.0 + w) + std::sqrt((3.0 - w) / (1.0 + w))) / (2.0 - std::sqrt((3.0 - w) * (1.0 + w)));
  }
  return kNaN;
}

double rt_extreme(ExtremeTriad triad, double w, double overlap_over_D) noexcept {
  const auto d = diameters_over_D(triad, w);
  // Work in units of D: D = 1.
  TriadOverlaps t{{0.5 * d[0], 0.5 * d[1], 0.5 * d[2]}, overlap_over_D, overlap_over_D, overlap_over_D};
  return rt_of_triad(t, 1.0);
}

double PolydisperseThresholds::of(ExtremeTriad triad) const noexcept {
  switch (triad) {
    case ExtremeTriad::SSS: return sss;
    case ExtremeTriad::LLL: return lll;
    case ExtremeTriad::SLL: return sll;
    case ExtremeTriad::SSL: return ssl;
  }
  return kNaN;
}

PolydisperseThresholds polydisperse_thresholds(double w, double overlap_over_D) noexcept {
  return {w,
          overlap_over_D,
          rt_extreme(ExtremeTriad::SSS, w, overlap_over_D),
          rt_extreme(ExtremeTriad::LLL, w, overlap_over_D),
          rt_extreme(ExtremeTriad::SLL, w, overlap_over_D),
          rt_extreme(ExtremeTriad::SSL, w, overlap_over_D)};
}

double throat_diameter_over_D(double overlap_over_D) noexcept {
  return (2.0 - kSqrt3) / kSqrt3 - (2.0 / kSqrt3) * overlap_over_D;
}

double rt_of_overlap(double overlap_over_D) noexcept {
  const double denominator = (2.0 - kSqrt3) - 2.0 * overlap_over_D;
  return denominator > 0.0 ? kSqrt3 / denominator : kInf;
}

double overlap_for_rt(double rt_target) noexcept {
  return 0.5 * ((2.0 - kSqrt3) - kSqrt3 / rt_target);
}

PlanarThroat triad_throat(const TriadOverlaps& t) noexcept {
  const auto& r = t.radii_m;
  return triad_throat_from_distances(r[0], r[1], r[2], r[0] + r[1] - t.overlap12_m, r[0] + r[2] - t.overlap13_m,
                                     r[1] + r[2] - t.overlap23_m);
}

double rt_of_triad(const TriadOverlaps& triad, double reference_diameter_m) noexcept {
  return rt_from_throat(triad_throat(triad), reference_diameter_m);
}

}  // namespace poresift::thresholds
