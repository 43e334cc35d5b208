#pragma once
// Closed-form trapping thresholds of Vyas et al., Sections 2 and 3. A trapping threshold is the
// size ratio R_t = D / d_p of the reference bed diameter D to the diameter d_p of the narrowest
// throat: fines with R = D / d_f > R_t pass it, fines with R < R_t are caught.
//
// Every closed form here has a twin computed from the general triad (geometry/triad.hpp); the
// tests hold the two to round-off, and both to the numbers the paper prints.
//
// Pure geometry: the thresholds under a pair force (Hertz overlaps, then these closed forms) are
// in contact/hertz_thresholds.hpp, a layer above, so that geometry does not depend on contact.
#include <array>
#include <string_view>

#include "poresift/geometry/triad.hpp"

namespace poresift::thresholds {

inline constexpr double kSqrt3 = 1.7320508075688772935;
// R_t0 = sqrt(3) / (2 - sqrt(3)) = 6.4641...: three identical rigid spheres in point contact (Dodds 1980).
inline constexpr double kRt0 = kSqrt3 / (2.0 - kSqrt3);
// Overlap delta/D at which three identical spheres close their throat: (2 - sqrt(3)) / 2 (Sec. 3).
inline constexpr double kSealingOverlap = (2.0 - kSqrt3) / 2.0;

// The four extreme triads of a size distribution of half-width w, diameters (1 - w) D (S) and
// (1 + w) D (L), all mutually touching (Sec. 2, Fig. 2).
enum class ExtremeTriad { SSS, LLL, SLL, SSL };
inline constexpr std::array<ExtremeTriad, 4> kExtremeTriads{ExtremeTriad::SSS, ExtremeTriad::LLL,
                                                            ExtremeTriad::SLL, ExtremeTriad::SSL};
std::string_view to_string(ExtremeTriad triad) noexcept;
// The three diameters of the triad in units of D.
std::array<double, 3> diameters_over_D(ExtremeTriad triad, double w) noexcept;

// The paper's own expressions: Eq. 1 (SSS), Eq. 2 (LLL), Eq. 4 (SLL) and Eq. 5 (SSL).
double rt_extreme_closed_form(ExtremeTriad triad, double w) noexcept;

// The same triad from the general triad throat, and, unlike the paper's equations, also with
// every pair overlapping by overlap_over_D * D (polydispersity and deformation together).
// +inf once sealed.
double rt_extreme(ExtremeTriad triad, double w, double overlap_over_D = 0.0) noexcept;

struct PolydisperseThresholds {
  double w = 0.0;
  double overlap_over_D = 0.0;
  double sss = 0.0;
  double lll = 0.0;
  double sll = 0.0;
  double ssl = 0.0;
  double of(ExtremeTriad triad) const noexcept;
};
PolydisperseThresholds polydisperse_thresholds(double w, double overlap_over_D = 0.0) noexcept;

// Identical spheres at overlap delta/D, centres D - delta apart (Sec. 3, Fig. 1c).
// d_p / D = (2 - sqrt 3)/sqrt 3 - (2/sqrt 3) delta/D  (Eq. 6); negative past sealing.
double throat_diameter_over_D(double overlap_over_D) noexcept;
// R_t = sqrt 3 / ((2 - sqrt 3) - 2 delta/D)  (Eq. 7); +inf at and past the sealing overlap.
double rt_of_overlap(double overlap_over_D) noexcept;
// The inverse of Eq. 7: the overlap at which R_t reaches rt_target. Because R_t rises with
// overlap, it is also the overlap limit that keeps R_t at or below the target. Negative for
// rt_target < R_t0 (a gap is needed); the sealing overlap for rt_target = +inf.
double overlap_for_rt(double rt_target) noexcept;

// Any triad given by its radii and pair overlaps (m): overlap12 between spheres 1 and 2, etc.;
// a negative overlap is a gap. R_t is measured against reference_diameter_m.
struct TriadOverlaps {
  std::array<double, 3> radii_m{};
  double overlap12_m = 0.0;
  double overlap13_m = 0.0;
  double overlap23_m = 0.0;
};
PlanarThroat triad_throat(const TriadOverlaps& triad) noexcept;
// R_t = D_ref / (2 rho); +inf when sealed, NaN when degenerate.
double rt_of_triad(const TriadOverlaps& triad, double reference_diameter_m) noexcept;
}  // namespace poresift::thresholds
