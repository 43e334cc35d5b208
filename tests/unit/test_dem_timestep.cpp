// dem time-step estimates against hand-computed numbers, and the guard's refusal message.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "poresift/dem/simulation.hpp"
#include "poresift/dem/timestep.hpp"

using namespace poresift;
using namespace poresift::dem;

namespace {
const contact::Material paper{5e7, 0.4, 0.8, 0.5, 2500.0};  // Vyas et al. / bench/liggghts/bed.in
}

TEST(DemTimeStep, RayleighTimeHandComputed) {
  // D = 5 mm: G = E / (2 (1 + nu)) = 5e7 / 2.8 = 1.7857142857e7 Pa; sqrt(rho / G) = sqrt(1.4e-4)
  // = 1.1832159566e-2 s/m; pi r sqrt(rho/G) = 9.2929564e-5 s; / (0.1631 * 0.4 + 0.8766 = 0.94184)
  // = 9.86681e-5 s.
  const double t = rayleigh_time(0.0025, paper);
  EXPECT_NEAR(t, 9.2929564e-5 / 0.94184, 1e-12);
  EXPECT_NEAR(t, 9.86681e-5, 1e-9);
  // LIGGGHTS check/timestep/gran (RESULTS.md): dt = 5e-6 is 5.1 % of the bed's Rayleigh time
  // and 30.4 % of an R = 6 fine's.
  EXPECT_NEAR(5e-6 / t, 0.0507, 5e-4);
  EXPECT_NEAR(5e-6 / rayleigh_time(0.0025 / 6.0, paper), 0.304, 1e-3);
}

TEST(DemTimeStep, HertzAndLinearContactTimes) {
  // Two r = 1 mm spheres of the paper material at 1 m/s (docs/contact_laws.md): 1.037434e-4 s.
  const double r = 0.001;
  const double m = sphere_mass(r, 2500.0);
  const double e_star = 5e7 / (2.0 * (1.0 - 0.16));
  EXPECT_NEAR(hertz_contact_time(m / 2.0, r / 2.0, e_star, 1.0), 1.037434e-4, 2e-9);
  EXPECT_NEAR(linear_contact_time(2.0, 8.0), std::acos(-1.0) * 0.5, 1e-15);

  Particles p;
  p.add({0, 0, 0}, r, m, 0);
  p.add({0.01, 0, 0}, 2 * r, sphere_mass(2 * r, 2500.0), 0);
  const contact::Material mats[] = {paper};
  const TimeStepReport rep = estimate_time_step(p, mats, {}, 1.0);
  EXPECT_EQ(rep.rayleigh_particle, 0u);
  EXPECT_DOUBLE_EQ(rep.rayleigh_time_s, rayleigh_time(r, paper));
  EXPECT_NEAR(rep.hertz_time_s, 1.037434e-4, 2e-9);  // the smallest spheres of the material
}

TEST(DemTimeStep, GuardRefusesWithTheLargestSafeValue) {
  const double t_r = rayleigh_time(0.0025, paper);
  TimeStepReport rep;
  rep.rayleigh_time_s = t_r;
  rep.rayleigh_particle = 7;
  EXPECT_NO_THROW(check_time_step(0.2 * t_r, rep, 0.2));
  EXPECT_NEAR(largest_safe_time_step(rep, 0.2), 1.973362e-5, 1e-10);
  try {
    check_time_step(5e-5, rep, 0.2);
    FAIL() << "dt = 5e-5 s was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("largest safe value is 1.973e-05 s"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle 7"), std::string::npos) << msg;
  }
  EXPECT_THROW(check_time_step(0.0, rep, 0.2), std::invalid_argument);
  // A larger fraction is accepted when configured.
  EXPECT_NO_THROW(check_time_step(5e-5, rep, 0.6));
}

TEST(DemTimeStep, SimulationAppliesTheGuard) {
  Particles p;
  p.add({0.01, 0.01, 0.01}, 0.0025, sphere_mass(0.0025, 2500.0), 0);
  SimulationConfig cfg;
  cfg.skin_m = 0.001;
  cfg.dt_s = 5e-5;  // 0.51 T_R
  bed::Box box{{0, 0, 0}, {0.05, 0.05, 0.05}, {true, true, true}};
  try {
    Simulation sim(p, {paper}, {}, box, cfg);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("largest safe value is 1.973e-05 s"), std::string::npos) << e.what();
  }
  cfg.max_time_step_fraction = 0.6;
  EXPECT_NO_THROW(Simulation(p, {paper}, {}, box, cfg));
}
