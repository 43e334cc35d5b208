// The fines and the bed each of its own material (PercolationConfig::fine_material, bed_material;
// the paper's Sec. 3: beds of E = 0.1-10 GPa, nu = 0.3 under fines of E = 5e7 Pa, nu = 0.4).
//
// One fine dropped head-on onto one frozen bed sphere, through the whole percolation run
// (PercolationConfig -> EngineConfig -> the Hertz-Mindlin pair): its contact lasts the Hertz time
// of the pair (Johnson, Contact Mechanics, 1985, Sec. 11.4; dem/timestep.hpp)
//   t_c = 2.8683 (m*^2 / (r* E*^2 v))^(1/5),  1/E* = (1 - nu_f^2)/E_f + (1 - nu_b^2)/E_b,
// with m* = m_f (the bed sphere does not move) and r* = r_b r_f / (r_b + r_f). The duration is
// read off the fine's state after the rebound, not counted in steps: with e = 1 (no dashpot) the
// forces are conservative, so the fine leaves the contact height z_c at its impact speed v_1, and
// the free flights before and after the contact are parabolas that velocity Verlet follows exactly
// (a constant force). From the final height z(T):
//   t_1 = time to cover the initial gap,  s = (v_1 - sqrt(v_1^2 - 2 g (z(T) - z_c))) / g,
//   t_c = T - t_1 - s.
// Tolerance 1e-3 of t_c. What separates the measurement from the formula: velocity Verlet with
// ~2700 steps per contact (error ~ (dt / t_c)^2 ~ 1e-7); the step on which contact begins and ends
// (the force there is that of an overlap below v dt = 5e-9 m, ~1e-3 of the peak overlap 4.6e-6 m,
// whose Hertz force is ~(1e-3)^(3/2) of the peak's); gravity during the contact (m g is 1.4e-4 of
// the peak force); the constant 2.8683, to 5 digits. The alternatives the test must tell apart are
// far outside it: the one-material E* (the fines' on both sides: t_c 29 % longer), the bed's on
// both sides (48 % shorter), and a rigid bed, E* = E_f / (1 - nu_f^2) (2.1 % shorter).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/timestep.hpp"
#include "poresift/percolation/run.hpp"

namespace {

using namespace poresift;

constexpr double kBedRadius = 2e-3;    // D = 4 mm, the paper's Sec. 3 bed
constexpr double kFineRadius = 2.5e-4;  // R = 8, the paper's Fig. 13
constexpr double kImpactSpeed = 0.5;    // m/s, downward
constexpr double kGap = 1e-6;           // m, between the surfaces at t = 0
constexpr double kG = 9.81;             // EngineConfig's gravity

// Elastic (e = 1) versions of the paper's materials.
constexpr contact::Material kFines{5e7, 0.4, 1.0, 0.5, 2500.0};
constexpr contact::Material kBed{1e9, 0.3, 1.0, 0.5, 2500.0};

bed::Bed one_sphere_bed() {
  bed::Bed b;
  b.box.lo = {0.0, 0.0, 0.0};
  b.box.hi = {0.02, 0.02, 0.02};
  b.box.periodic = {true, true, false};
  b.reference_diameter_m = 2.0 * kBedRadius;
  b.add(1, 1, {0.01, 0.01, 0.005}, kBedRadius);
  return b;
}

struct Impact {
  double contact_time_s = 0.0;
  double impact_speed_m_s = 0.0;  // v_1, at first touch
  double exit_speed_error = 0.0;  // |v_z(T)| / (v_1 - g s) - 1: elastic
  percolation::TimeStepReport time_step;
};

Impact drop(const contact::Material& bed_material) {
  const bed::Bed bed = one_sphere_bed();
  const double z_contact = 0.005 + kBedRadius + kFineRadius;
  percolation::PercolationConfig c;
  c.fines = {percolation::Fine{{0.01, 0.01, z_contact + kGap}, kFineRadius, {0.0, 0.0, -kImpactSpeed}}};
  c.fine_material = kFines;
  c.bed_material = bed_material;
  c.dt_s = 1e-8;
  c.time_s = 6e-5;  // the contact (27-35 us) and ~25 us of flight after it
  c.sample_interval_s = c.time_s;
  c.threads = 1;
  c.exact = true;
  percolation::PercolationRun run(bed, c);
  EXPECT_EQ(run.run(), run::Outcome::finished);
  const percolation::PercolationResult r = run.result();
  const percolation::FineState& f = r.fines.at(0);
  EXPECT_EQ(f.contacts, 0u) << "still in contact at the end";
  EXPECT_GT(f.velocity_m_s.z, 0.0) << "not rebounding";

  Impact out;
  const double v0 = kImpactSpeed;
  const double t1 = (std::sqrt(v0 * v0 + 2.0 * kG * kGap) - v0) / kG;
  const double v1 = v0 + kG * t1;
  const double h = f.position_m.z - z_contact;
  const double s = (v1 - std::sqrt(v1 * v1 - 2.0 * kG * h)) / kG;
  out.contact_time_s = r.time_s - t1 - s;
  out.impact_speed_m_s = v1;
  out.exit_speed_error = f.velocity_m_s.z / (v1 - kG * s) - 1.0;
  out.time_step = r.time_step;
  return out;
}

double hertz_time(double e_star, double v) {
  const double m = dem::sphere_mass(kFineRadius, kFines.density_kg_m3);
  return dem::hertz_contact_time(m, contact::effective_radius(kBedRadius, kFineRadius), e_star, v);
}

// E* of two materials, 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2, written out here.
double two_material_modulus(const contact::Material& a, const contact::Material& b) {
  return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa +
                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa);
}

TEST(PercolationMaterials, HeadOnImpactLastsTheHertzTimeOfTheTwoMaterialPair) {
  const Impact got = drop(kBed);
  const double e_pair = two_material_modulus(kFines, kBed);  // 5.65e7 Pa
  const double e_fines = two_material_modulus(kFines, kFines);  // 2.98e7 Pa: one material, the fines'
  const double e_bed = two_material_modulus(kBed, kBed);  // 5.49e8 Pa: one material, the bed's
  const double e_rigid = kFines.youngs_modulus_pa / (1.0 - kFines.poisson_ratio * kFines.poisson_ratio);
  const double v = got.impact_speed_m_s;
  const double want = hertz_time(e_pair, v);
  std::printf("[measured] fine E 5e7 nu 0.4 on bed E 1e9 nu 0.3 at %.6g m/s: contact %.6e s; Hertz, two-material "
              "E* %.4g Pa: %.6e s (rel. err %.2e); one-material (fines') E* %.4g: %.6e s; bed's %.4g: %.6e s; "
              "rigid bed %.4g: %.6e s; exit speed rel. err %.2e\n",
              v, got.contact_time_s, e_pair, want, got.contact_time_s / want - 1.0, e_fines, hertz_time(e_fines, v),
              e_bed, hertz_time(e_bed, v), e_rigid, hertz_time(e_rigid, v), got.exit_speed_error);
  EXPECT_NEAR(got.contact_time_s / want, 1.0, 1e-3);
  EXPECT_GT(std::abs(got.contact_time_s / hertz_time(e_fines, v) - 1.0), 0.2);
  EXPECT_GT(std::abs(got.contact_time_s / hertz_time(e_bed, v) - 1.0), 0.4);
  EXPECT_GT(std::abs(got.contact_time_s / hertz_time(e_rigid, v) - 1.0), 0.015);
  EXPECT_NEAR(got.exit_speed_error, 0.0, 1e-4);  // e = 1: it leaves as fast as it came
  // The run's time-step report (summary.json's steps per contact) is of the same pair.
  EXPECT_DOUBLE_EQ(got.time_step.hertz_time_1m_s_s, hertz_time(e_pair, 1.0));
}

// The default, one material on both sides, measured the same way: the method itself, and the
// default path (bed_material = paper_material's elastic constants = the fines').
TEST(PercolationMaterials, HeadOnImpactOfOneMaterialLastsItsHertzTime) {
  const Impact got = drop(kFines);
  const double want = hertz_time(two_material_modulus(kFines, kFines), got.impact_speed_m_s);
  std::printf("[measured] one material (E 5e7, nu 0.4): contact %.6e s, Hertz %.6e s (rel. err %.2e)\n",
              got.contact_time_s, want, got.contact_time_s / want - 1.0);
  EXPECT_NEAR(got.contact_time_s / want, 1.0, 1e-3);
  // A stiffer bed shortens the contact: fewer steps per contact in the report.
  EXPECT_GT(got.time_step.steps_per_contact_1m_s, drop(kBed).time_step.steps_per_contact_1m_s * 1.25);
}

}  // namespace
