// The worked example of docs/contact_laws.md ("How to add a contact law"): Hooke with viscous
// damping (contact/hooke_viscous.hpp), registered in contact/laws.hpp, run end to end by
// dem::Simulation and held to its closed form. A head-on impact of two equal spheres without the
// no-attraction clamp is a damped oscillator in delta while they touch, of damping ratio
// zeta = gamma_n / (2 sqrt(k_n m*)); they separate with the restitution coefficient
//   e = exp(-pi zeta / sqrt(1 - zeta^2))
// (e.g. Schwager & Poeschel, Phys. Rev. E 78 (2008) 051304, Eq. 3 for the linear dashpot).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <variant>

#include "poresift/contact/laws.hpp"
#include "poresift/dem/simulation.hpp"

using namespace poresift;

namespace {

struct Impact {
  double restitution = 0.0;
  double contact_time_s = 0.0;
};

// Two spheres of radius r approaching head-on at relative speed 2 v; returns the measured e and
// contact duration.
Impact head_on(double zeta, double k_n, double steps_per_contact) {
  const double r = 1e-3, v = 0.25, rho = 2500.0;
  const double m = dem::sphere_mass(r, rho);
  const double m_star = 0.5 * m;
  const double gamma_n = 2.0 * zeta * std::sqrt(k_n * m_star);
  dem::Particles p;
  const double gap = 1e-5;
  p.add({0.0, 0.0, 0.0}, r, m, 0, 0, {v, 0.0, 0.0});
  p.add({2.0 * r + gap, 0.0, 0.0}, r, m, 0, 0, {-v, 0.0, 0.0});
  dem::SimulationConfig c;
  c.law = contact::HookeViscousLaw::Parameters{.normal_stiffness_n_m = k_n, .normal_damping_n_s_m = gamma_n};
  c.limit_force = false;  // the closed form has no clamp
  const double t_c = std::numbers::pi / std::sqrt(k_n / m_star);  // undamped; the damped one is longer
  c.dt_s = t_c / steps_per_contact;
  c.skin_m = 2e-4;
  const bed::Box box{{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}, {false, false, false}};
  dem::Simulation sim(p, {contact::Material{5e7, 0.4, 0.5, 0.0, rho}}, {}, box, c);
  // The registered law is the one the engine runs, and its time-step bound is the guard's.
  EXPECT_EQ(contact::law_name(sim.config().law), "hooke_viscous");
  EXPECT_EQ(sim.time_step_report().basis, contact::TimeStepBasis::contact_time);
  EXPECT_DOUBLE_EQ(sim.time_step_report().contact_time_s, t_c);
  bool touched = false;
  std::size_t first = 0, last = 0;
  for (std::size_t s = 1; s < 100000; ++s) {
    sim.step();
    const auto& x = sim.particles().position_m;
    const bool touching = x[1].x - x[0].x < 2.0 * r;
    if (touching && !touched) first = s;
    if (touching) {
      touched = true;
      last = s;
    }
    if (touched && !touching) break;
  }
  const auto& u = sim.particles().velocity_m_s;
  return {(u[1].x - u[0].x) / (2.0 * v), static_cast<double>(last - first + 1) * c.dt_s};
}

}  // namespace

TEST(ContactHookeViscous, HeadOnRestitutionIsTheDampedOscillatorsClosedForm) {
  // 4000 steps per undamped contact: the dashpot sees half-step velocities, a first-order error in
  // omega_0 dt = pi/4000 times zeta, about 4e-4 on e at zeta = 0.5 (as ContactSingleLinear).
  for (double zeta : {0.0, 0.05, 0.2, 0.5}) {
    const Impact i = head_on(zeta, 1e4, 4000.0);
    const double e = std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
    const double m_star = 0.5 * dem::sphere_mass(1e-3, 2500.0);
    const double t_c = std::numbers::pi / (std::sqrt(1e4 / m_star) * std::sqrt(1.0 - zeta * zeta));
    std::printf("[measured] hooke_viscous zeta %.2f: e %.6f (closed form %.6f), t_c %.6g s (closed form %.6g s)\n",
                zeta, i.restitution, e, i.contact_time_s, t_c);
    EXPECT_NEAR(i.restitution, e, 1e-3) << "zeta " << zeta;
    EXPECT_NEAR(i.contact_time_s, t_c, 2e-3 * t_c) << "zeta " << zeta;
  }
}
