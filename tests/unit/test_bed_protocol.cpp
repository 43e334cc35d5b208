// The pieces of the bed protocols: the FIRE kernel, the equilibrium measures, the force-balance
// estimates, time steps, scaling and validation (packing/fire.hpp, equilibrium.hpp, settling.hpp,
// compression.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "poresift/packing/compression.hpp"
#include "poresift/packing/equilibrium.hpp"
#include "poresift/packing/fire.hpp"
#include "poresift/packing/settling.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/dem/simulation.hpp"
#include "poresift/dem/timestep.hpp"

using namespace poresift;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// A column of spheres on a floor under gravity, linear springs, lightly damped (e = 0.9).
dem::Simulation column(std::size_t n, double k, double restitution, const std::vector<double>& lift = {}) {
  const double r = 2.5e-3;
  dem::Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    const double dz = i < lift.size() ? lift[i] : 0.0;
    p.add({0.01, 0.01, r + 2.0 * r * static_cast<double>(i) - 1e-6 + dz}, r, dem::sphere_mass(r, 2500.0), 0);
  }
  dem::SimulationConfig c;
  c.law = contact::LinearLaw::Parameters{.normal_stiffness_n_m = k};
  c.gravity_m_s2 = {0.0, 0.0, -9.81};
  c.dt_s = 0.1 * dem::linear_contact_time(0.5 * dem::sphere_mass(r, 2500.0), k);
  c.skin_m = 1e-3;
  c.threads = 1;
  bed::Box box;
  box.lo = {0.0, 0.0, 0.0};
  box.hi = {0.02, 0.02, 0.1};
  return dem::Simulation(p, {contact::Material{5e7, 0.4, restitution, 0.0, 2500.0}}, {dem::fixed_wall(2, true, 0.0)}, box, c);
}

}  // namespace

// ---- FIRE ----

TEST(BedFire, MixesTowardsTheForceWhenGoingDownhill) {
  std::vector<Vec3> v{{1.0, 1.0, 0.0}}, f{{0.0, 2.0, 0.0}}, w, t;
  packing::FireOptions o;
  packing::FireState s;
  s.alpha = 0.1;
  const double power = packing::fire_mix(v, f, w, t, o, s);
  EXPECT_DOUBLE_EQ(power, 2.0);
  // v <- 0.9 v + 0.1 |v| F/|F|
  EXPECT_DOUBLE_EQ(v[0].x, 0.9);
  EXPECT_DOUBLE_EQ(v[0].y, 0.9 + 0.1 * std::sqrt(2.0));
  EXPECT_EQ(s.positive_steps, 1u);
  EXPECT_EQ(s.quenches, 0u);
  EXPECT_DOUBLE_EQ(s.alpha, 0.1);  // no decay within delay_steps
}

TEST(BedFire, QuenchesWhenGoingUphill) {
  std::vector<Vec3> v{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}}, f{{-1.0, 0.0, 0.0}, {0.0, 0.5, 0.0}};
  std::vector<Vec3> w{{0.0, 0.0, 3.0}, {0.0, 0.0, 0.0}}, t{{0.0, 0.0, -1.0}, {0.0, 0.0, 0.0}};
  packing::FireOptions o;
  packing::FireState s;
  s.alpha = 0.02;
  s.positive_steps = 40;
  EXPECT_LT(packing::fire_mix(v, f, w, t, o, s), 0.0);  // -1 + 0.5 - 3
  for (const auto& x : v) EXPECT_EQ(x, Vec3{});
  for (const auto& x : w) EXPECT_EQ(x, Vec3{});
  EXPECT_DOUBLE_EQ(s.alpha, o.alpha_start);
  EXPECT_EQ(s.positive_steps, 0u);
  EXPECT_EQ(s.quenches, 1u);
}

TEST(BedFire, AlphaShrinksAfterTheDelay) {
  packing::FireOptions o;
  o.delay_steps = 2;
  packing::FireState s;
  s.alpha = 0.1;
  for (int k = 0; k < 4; ++k) {
    std::vector<Vec3> v{{1.0, 0.0, 0.0}}, f{{1.0, 0.0, 0.0}}, w, t;
    packing::fire_mix(v, f, w, t, o, s);
  }
  EXPECT_DOUBLE_EQ(s.alpha, 0.1 * o.alpha_decay * o.alpha_decay);  // steps 3 and 4
}

TEST(BedFire, AtRestStaysAtRest) {
  // Frozen particles: F = 0 and v = 0 stay so, and do not spoil the others' mixing.
  std::vector<Vec3> v{{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, f{{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, w, t;
  packing::FireOptions o;
  packing::FireState s;
  packing::fire_mix(v, f, w, t, o, s);
  EXPECT_EQ(v[0], Vec3{});
  EXPECT_DOUBLE_EQ(v[1].x, 1.0);
}

TEST(BedFire, RelaxesAColumnFasterThanItsDashpots) {
  // A column of 6 spheres dropped 2 um apart onto each other: the lightly damped column rings for
  // thousands of contact periods, FIRE stops it in a few.
  const std::vector<double> lift{0, 2e-6, 4e-6, 6e-6, 8e-6, 1e-5};
  const auto steps_to_rest = [&](bool fire) {
    dem::Simulation sim = column(6, 1e4, 0.9, lift);
    packing::FireOptions o;
    packing::FireState s;
    for (std::size_t n = 1; n <= 400000; ++n) {
      sim.step();
      if (fire) packing::fire_update(sim, o, s);
      if (n % 50 == 0 && packing::measure_equilibrium(sim).unbalanced_force_ratio < 1e-6) return n;
    }
    return std::size_t{400000};
  };
  const std::size_t with_fire = steps_to_rest(true), damped = steps_to_rest(false);
  EXPECT_LT(with_fire, 5000u);
  EXPECT_LT(10 * with_fire, damped) << "FIRE " << with_fire << " steps, dashpots " << damped;
}

// ---- equilibrium measures ----

TEST(BedEquilibrium, SphereOnTheFloorIsBalancedAndARattler) {
  // One sphere at its static overlap m g / k: no unbalanced force, one contact carrying m g.
  const double k = 1e4, r = 2.5e-3, m = dem::sphere_mass(r, 2500.0);
  dem::Particles p;
  p.add({0.01, 0.01, r - m * 9.81 / k}, r, m, 0);
  dem::SimulationConfig c;
  c.law = contact::LinearLaw::Parameters{.normal_stiffness_n_m = k};
  c.gravity_m_s2 = {0.0, 0.0, -9.81};
  c.dt_s = 1e-5;
  c.skin_m = 1e-3;
  bed::Box box;
  box.hi = {0.02, 0.02, 0.1};
  const dem::Simulation sim(p, {contact::Material{5e7, 0.4, 0.5, 0.1, 2500.0}}, {dem::fixed_wall(2, true, 0.0)}, box, c);
  const packing::EquilibriumMeasures e = packing::measure_equilibrium(sim);
  EXPECT_EQ(e.contacts, 1u);
  EXPECT_NEAR(e.mean_contact_force_n, m * 9.81, 1e-12 * m * 9.81);
  EXPECT_LT(e.unbalanced_force_ratio, 1e-9);
  EXPECT_EQ(e.rattlers, 1u);  // one contact: not load-bearing
  EXPECT_EQ(packing::contact_counts(sim), std::vector<std::uint32_t>{1});
  EXPECT_DOUBLE_EQ(packing::lifting_energy_j(sim, 2.0 * r), m * 9.81 * 2.0 * r);
}

TEST(BedEquilibrium, FreeFlightIsNotStatic) {
  dem::Simulation sim = column(3, 1e4, 0.5, {0.01, 0.01, 0.01});  // all lifted off the floor
  const packing::EquilibriumMeasures e = packing::measure_equilibrium(sim);
  EXPECT_EQ(e.contacts, 0u);
  EXPECT_TRUE(std::isinf(e.unbalanced_force_ratio));
  packing::StaticCriteria c;
  const auto check = packing::check_static(sim, c, 1.0, 5e-3, sim.particles().position_m, 0.0, 0.0);
  EXPECT_FALSE(check.passed);
}

TEST(BedEquilibrium, FirstCheckNeedsAReference) {
  dem::Simulation sim = column(3, 1e4, 0.5);
  packing::StaticCriteria c;
  c.unbalanced_force_ratio = 1e9;  // only the displacement test can fail
  c.kinetic_energy_ratio = 1e9;
  EXPECT_FALSE(packing::check_static(sim, c, 1.0, 5e-3, {}, 0.0, 0.0).passed);
  EXPECT_TRUE(packing::check_static(sim, c, 1.0, 5e-3, sim.particles().position_m, 0.0, 0.0).passed);
  c.displacement_over_D = -1.0;  // off
  EXPECT_TRUE(packing::check_static(sim, c, 1.0, 5e-3, {}, 0.0, 0.0).passed);
}

TEST(BedEquilibrium, PressureTest) {
  dem::Simulation sim = column(3, 1e4, 0.5);
  packing::StaticCriteria c;
  c.unbalanced_force_ratio = 1e9;
  c.kinetic_energy_ratio = 1e9;
  c.displacement_over_D = -1.0;
  c.pressure_tolerance = 1e-3;
  EXPECT_TRUE(packing::check_static(sim, c, 1.0, 5e-3, {}, 1000.5, 1000.0).passed);
  const auto off = packing::check_static(sim, c, 1.0, 5e-3, {}, 1002.0, 1000.0);
  EXPECT_FALSE(off.passed);
  EXPECT_NEAR(off.pressure_error, 2e-3, 1e-15);
}

// ---- estimates ----

TEST(BedCompression, ForceBalanceEstimate) {
  // <f> = pi D^2 P / (z phi), and the Hertz overlap is the inverse of contact::hertz_force.
  const double D = 4e-3;
  EXPECT_DOUBLE_EQ(packing::mean_contact_force_estimate(1e3, D, 6.0, 0.64), std::numbers::pi * D * D * 1e3 / (6.0 * 0.64));
  const double e_star = contact::effective_modulus({1e9, 0.3}, {1e9, 0.3});
  EXPECT_DOUBLE_EQ(e_star, 1e9 / (2.0 * (1.0 - 0.09)));
  const double f = contact::hertz_force(e_star, D / 4.0, 3e-6);
  EXPECT_NEAR(packing::hertz_overlap_over_D(f, e_star, D), 3e-6 / D, 1e-12);
  // The brief's check: E = 1 GPa, P = 1e3 Pa is far below the paper's 0.65 %.
  const double est = packing::force_balance_overlap_over_D(1e3, {1e9, 0.3, 0.8, 0.5, 2500.0}, D, 6.0, 0.64);
  EXPECT_NEAR(est, 1.709e-4, 0.001e-4);
  // delta ~ (P/E)^(2/3): E/P alone matters.
  EXPECT_NEAR(packing::force_balance_overlap_over_D(1e4, {1e10, 0.3, 0.8, 0.5, 2500.0}, D, 6.0, 0.64), est, 1e-15);
}

TEST(BedSettling, TimeStepIsAFractionOfTheSmallestContactTime) {
  packing::SettlingOptions o;
  o.distribution.kind = bed::SizeDistributionKind::uniform;
  o.distribution.half_width = 0.5;
  const double m_star = 0.5 * dem::sphere_mass(0.5 * 2.5e-3, 2500.0);  // two 2.5 mm spheres
  packing::SettlingStage stage;
  stage.normal_stiffness_n_m = 1e4;
  stage.time_step_fraction = 0.1;
  EXPECT_NEAR(packing::settling_time_step(o, stage), 0.1 * std::numbers::pi * std::sqrt(m_star / 1e4), 1e-15);
  for (const auto& s : packing::SettlingOptions::default_settling_stages()) EXPECT_EQ(s.time_step_fraction, 0.1);
}

TEST(BedSettling, WithParticlesKeepsTheAspectRatio) {
  packing::SettlingOptions o;
  const packing::SettlingOptions s = packing::with_particles(o, 1875);  // 15000 / 8
  EXPECT_EQ(s.particles, 1875u);
  EXPECT_NEAR(s.side_x_over_D, 10.0, 1e-12);
  EXPECT_NEAR(s.side_y_over_D, 10.0, 1e-12);
  packing::CompressionOptions c;
  const packing::CompressionOptions t = packing::with_particles(c, 1250);
  EXPECT_NEAR(t.side_over_D, 8.0, 1e-12);
}

TEST(BedSettling, DefaultStagesSettleSoftThenStiffen) {
  const auto stages = packing::SettlingOptions::default_settling_stages();
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[0].relaxation, packing::Relaxation::damped);
  EXPECT_EQ(stages[1].relaxation, packing::Relaxation::fire);
  EXPECT_LT(stages[0].normal_stiffness_n_m, stages[1].normal_stiffness_n_m);
  EXPECT_NE(packing::describe(packing::SettlingOptions{}).find("fire"), std::string::npos);
}

TEST(BedSettling, RefusesBadOptions) {
  packing::SettlingOptions o;
  o.stages.clear();
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("at least one stage"), std::string::npos);
  o = {};
  o.stages[1].time_step_fraction = 0.5;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("stages[1].time_step_fraction"), std::string::npos);
  o = {};
  o.stages[1].normal_stiffness_n_m = -1.0;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("stages[1].normal_stiffness_n_m"), std::string::npos);
  o = {};
  o.material.friction = -0.1;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("friction"), std::string::npos);
}

TEST(BedCompression, RefusesBadOptions) {
  packing::CompressionOptions o;
  o.pressure_pa = 0.0;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("pressure_pa"), std::string::npos);
  o.target_mean_overlap = 0.2;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("target_mean_overlap"), std::string::npos);
  o.target_mean_overlap = 0.01;
  EXPECT_EQ(message_of([&] { packing::validate(o); }), "");
  o.ls_box_packing_fraction = 0.8;
  EXPECT_NE(message_of([&] { packing::validate(o); }).find("ls_box_packing_fraction"), std::string::npos);
}

TEST(BedProtocol, RelaxationNames) {
  EXPECT_EQ(packing::parse_relaxation("fire"), packing::Relaxation::fire);
  EXPECT_EQ(packing::parse_relaxation("damped"), packing::Relaxation::damped);
  EXPECT_FALSE(packing::parse_relaxation("FIRE").has_value());
  EXPECT_EQ(packing::name(packing::Relaxation::fire), "fire");
}
