// The three-particle test of Vyas et al., "Improved velocity-Verlet algorithm for the discrete
// element method", Comput. Phys. Commun. 310 (2025) 109524, run through dem::Simulation: a fine
// sphere resting on the groove (the neck) between two frozen touching large spheres, displaced
// slightly along the groove. The top of the groove is a saddle. The fine can roll round the neck
// without slipping at either contact (it spins about the line of centres), so no friction can
// hold it: it rolls off and leaves the spheres above the equator. For rigid rolling from rest at
// angle phi0, contact is lost at cos(phi) = 2 cos(phi0) / (k + 2), k = 1 + (2/5) (R + r)^2 / rho^2,
// rho = sqrt((R + r)^2 - R^2): z/rho = 0.27 for D/d = 20.
//
// Standard velocity Verlet computes the contact-point velocity from half-step velocities and the
// full-step normal. For the rolling fine the spin term w x (c n) then carries an error
// c w x (n(t + dt) - n(t + dt/2)), of one sign in every step, along the meridian of the contact
// (towards the neck). The tangential spring accumulates it and pushes the fine into the wedge
// between the spheres: its overlap grows, and with it the Coulomb limit. Where the wedge is
// self-locking, mu > rho / R (the tangent of the wedge's half-angle), the fine is held, rolls round
// under the neck and never falls. The synchronized scheme (LAMMPS `synchronized_verlet`) splits
// the velocity against the half-step normal and removes the error.
//
// The reference is the deck the paper's first author added to LAMMPS with the scheme
// (lammps/lammps PR #4351: examples/granular/in.sync_verlet, 3ps.dat, and its log
// log.18Feb25.sync_verlet.g++.1): D = 10 mm, d = 0.5 mm (D/d = 20), hooke k_n = 1e4 N/m, e = 0.5,
// tangential linear_history k_t = 8235 N/m without tangential damping, mu = 0.5, dt = 1e-6 s, the
// fine displaced by 1 degree round the groove. The standard numbers below come from Debian's LAMMPS
// (20220106, no synchronized_verlet) on the same deck, with `damping mass_velocity` set to the
// same coefficient (coeff_restitution did not exist yet).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "poresift/dem/simulation.hpp"

using namespace poresift;
using namespace poresift::dem;
using contact::TangentialScheme;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const bed::Box kOpenBox{{-1, -1, -1}, {1, 1, 1}, {false, false, false}};

struct Groove {
  double big_radius_m = 0.0;
  double fine_radius_m = 0.0;
  Vec3 left_m, right_m;  // frozen large spheres, touching on the groove axis (x)
  Vec3 fine_m;           // start, touching both
  contact::Material material;
  SimulationConfig config;
  // rho: radius of the circle of fine-centre positions touching both spheres (around the axis)
  double rho_m() const {
    const double s = big_radius_m + fine_radius_m;
    return std::sqrt(s * s - big_radius_m * big_radius_m);
  }
};

struct GrooveRun {
  double lost_s = -1.0;       // first time the fine touches only one sphere or none; < 0: never
  double lost_z_m = 0.0;      // its height then (the groove axis at z = 0)
  double min_z_in_contact_m = kInf;
  double rest_overlap_m = 0.0;   // overlap with the right sphere at the first probe (settled)
  double probe_overlap_m = 0.0;  // ... at the second probe
  std::vector<double> kinetic_j;  // translational KE at the requested steps
};

// Runs n_steps. probe_steps: {settled, late} steps at which the overlap is read; ke_steps: steps
// at which the translational kinetic energy (LAMMPS's thermo `ke`) is recorded.
GrooveRun run_groove(const Groove& g, TangentialScheme scheme, double dt_s, std::size_t n_steps,
                     std::size_t settled_step, std::size_t probe_step, const std::vector<std::size_t>& ke_steps) {
  Particles p;
  const std::uint32_t frozen = p.groups.add({"large", true});
  const double rho_material = g.material.density_kg_m3;
  p.add(g.fine_m, g.fine_radius_m, sphere_mass(g.fine_radius_m, rho_material), 0, 0);
  p.add(g.left_m, g.big_radius_m, sphere_mass(g.big_radius_m, rho_material), 0, frozen);
  p.add(g.right_m, g.big_radius_m, sphere_mass(g.big_radius_m, rho_material), 0, frozen);
  SimulationConfig c = g.config;
  c.scheme = scheme;
  c.dt_s = dt_s;
  Simulation sim(p, {g.material}, {}, kOpenBox, c);
  GrooveRun out;
  const double touch = g.big_radius_m + g.fine_radius_m;
  std::size_t next_ke = 0;
  for (std::size_t s = 1; s <= n_steps; ++s) {
    sim.step();
    const Vec3& x = sim.particles().position_m[0];
    const double d_left = norm(x - g.left_m), d_right = norm(x - g.right_m);
    if (out.lost_s < 0.0) {
      if (d_left >= touch || d_right >= touch) {
        out.lost_s = sim.time_s();
        out.lost_z_m = x.z;
      } else {
        out.min_z_in_contact_m = std::min(out.min_z_in_contact_m, x.z);
      }
    }
    if (s == settled_step) out.rest_overlap_m = touch - d_right;
    if (s == probe_step) out.probe_overlap_m = touch - d_right;
    if (next_ke < ke_steps.size() && s == ke_steps[next_ke]) {
      out.kinetic_j.push_back(sim.kinetic_energy().translational_j);
      ++next_ke;
    }
  }
  return out;
}

const char* name(TangentialScheme s) { return s == TangentialScheme::synchronized ? "synchronized" : "standard"; }

void print(const Groove& g, TangentialScheme s, double dt, const GrooveRun& r) {
  const double rho = g.rho_m();
  std::printf("groove D/d = %.3g, %s, dt = %.3g s: contact lost at t = %.5f s (z/rho = %.3f); while touching both "
              "min z/rho = %.4f; overlap %.3e m settled, %.3e m later (x %.3g)\n",
              g.big_radius_m / g.fine_radius_m, name(s), dt, r.lost_s, r.lost_z_m / rho, r.min_z_in_contact_m / rho,
              r.rest_overlap_m, r.probe_overlap_m, r.probe_overlap_m / r.rest_overlap_m);
}

// The LAMMPS deck (3ps.dat: atom 1 the fine, atoms 2, 3 the large spheres).
Groove lammps_deck() {
  Groove g;
  g.big_radius_m = 0.005;
  g.fine_radius_m = 0.00025;
  g.left_m = {0.0, 0.0, 0.0};
  g.right_m = {0.01, 0.0, 0.0};
  g.fine_m = {0.005, 2.7937481665024794e-05, 0.0016005372526493155};
  g.material = {5e8, 0.3, 0.5, 0.5, 2500.0};  // e = 0.5, mu = 0.5; E, nu unused by the linear law
  SimulationConfig& c = g.config;
  c.gravity_m_s2 = {0, 0, -9.81};
  c.skin_m = 0.0005;
  c.law = contact::LinearLaw::Parameters{.normal_stiffness_n_m = 1e4, .tangential_stiffness_n_m = 8235};
  c.limit_force = false;                               // no limit_damping in the deck
  c.tangential_damping = false;                        // linear_history 8235 0 0.5: x_gamma,t = 0
  c.coulomb_limit = contact::CoulombLimit::total_force;  // LAMMPS pair granular
  return g;
}

// The groove of the project's material (Hertz-Mindlin, E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5,
// rho = 2500 kg/m^3) with poresift's default contact options, D = 5 mm, the fine displaced by
// phi0 round the groove.
Groove paper_material_groove(double diameter_ratio, double phi0_rad) {
  Groove g;
  g.big_radius_m = 0.0025;
  g.fine_radius_m = g.big_radius_m / diameter_ratio;
  g.left_m = {-g.big_radius_m, 0, 0};
  g.right_m = {g.big_radius_m, 0, 0};
  const double rho = g.rho_m();
  g.fine_m = {0, rho * std::sin(phi0_rad), rho * std::cos(phi0_rad)};
  g.material = {5e7, 0.4, 0.8, 0.5, 2500.0};
  g.config.gravity_m_s2 = {0, 0, -9.81};
  g.config.skin_m = g.fine_radius_m;
  return g;
}

}  // namespace

// The LAMMPS deck. Synchronized: the fine rolls off and leaves the spheres at t = 0.1467 s,
// z = 0.32 rho; the kinetic energy follows LAMMPS's own log of this deck. Standard: the fine
// is wedged by its tangential springs, rolls once round under the neck (down to z = -rho) and
// is still touching both spheres after 0.2 s; LAMMPS's standard pair granular does the same.
TEST(DemGroove, LammpsSyncVerletDeck) {
  const Groove g = lammps_deck();
  const double rho = g.rho_m();
  const double dt = 1e-6;
  const std::vector<std::size_t> ke_steps{30000, 90000, 120000, 180000};
  // LAMMPS log.18Feb25.sync_verlet.g++.1 (thermo ke, synchronized_verlet).
  const std::vector<double> lammps_sync{1.0732325e-13, 8.3124767e-12, 6.2344723e-11, 1.2744453e-08};
  // Debian LAMMPS 20220106, the same deck without synchronized_verlet.
  const std::vector<double> lammps_standard{1.073251135e-13, 8.312901202e-12, 6.234857603e-11, 9.689411153e-10};

  const GrooveRun sync = run_groove(g, TangentialScheme::synchronized, dt, 200000, 10000, 140000, ke_steps);
  const GrooveRun standard = run_groove(g, TangentialScheme::standard, dt, 200000, 10000, 140000, ke_steps);
  print(g, TangentialScheme::synchronized, dt, sync);
  print(g, TangentialScheme::standard, dt, standard);
  for (std::size_t k = 0; k < ke_steps.size(); ++k)
    std::printf("  step %6zu: KE synchronized %.8e (LAMMPS %.8e), standard %.8e (LAMMPS %.8e)\n", ke_steps[k],
                sync.kinetic_j[k], lammps_sync[k], standard.kinetic_j[k], lammps_standard[k]);

  ASSERT_EQ(sync.kinetic_j.size(), ke_steps.size());
  ASSERT_EQ(standard.kinetic_j.size(), ke_steps.size());
  // Both follow LAMMPS's kinetic energy over 6 orders of magnitude. Measured: synchronized within
  // 6.5e-5 (LAMMPS applies the normal force along the half-step normal, poresift along the
  // full-step one; with LAMMPS's choice the difference drops to 1e-6, docs/contact_laws.md),
  // standard within 8e-5 (LAMMPS's spin term uses the radius r, poresift r - delta/2). 3e-4 is
  // 4x that and far below the factor 13 that separates the schemes at step 180000.
  for (std::size_t k = 0; k < ke_steps.size(); ++k) {
    EXPECT_NEAR(sync.kinetic_j[k] / lammps_sync[k], 1.0, 3e-4) << "step " << ke_steps[k];
    EXPECT_NEAR(standard.kinetic_j[k] / lammps_standard[k], 1.0, 3e-4) << "step " << ke_steps[k];
  }
  // Synchronized: leaves above the equator, at the time LAMMPS's log leaves the rolling branch
  // (its KE jumps between steps 144000 and 147000; measured here 0.1467 s, z/rho = 0.32, rigid
  // rolling 0.27).
  EXPECT_GT(sync.lost_s, 0.144);
  EXPECT_LT(sync.lost_s, 0.150);
  EXPECT_GT(sync.lost_z_m / rho, 0.0);
  EXPECT_LT(sync.lost_z_m / rho, 0.5);
  // ... having stayed at its settled overlap until then (measured x0.94).
  EXPECT_NEAR(sync.probe_overlap_m / sync.rest_overlap_m, 1.0, 0.2);
  // Standard: never leaves, and passes the bottom of the neck touching both spheres (measured
  // min z/rho = -0.9999), wedged by an overlap that grew x25 by 0.14 s.
  EXPECT_LT(standard.lost_s, 0.0);
  EXPECT_LT(standard.min_z_in_contact_m / rho, -0.99);
  EXPECT_GT(standard.probe_overlap_m / standard.rest_overlap_m, 10.0);
}

// The project's material and default contact options (Hertz-Mindlin, limit_force, tangential
// damping, LIGGGHTS's spring-only Coulomb limit) at D/d = 20 and dt = 1e-6 s (0.2 of the fine's
// Rayleigh time). Synchronized: contact lost at t = 0.1032 s, z = 0.20 rho, the same to 1e-4 s at
// dt = 2e-6, 5e-7 and 2.5e-7 s: converged. Standard: held under the neck at dt = 1e-6 and 2e-6 s;
// it converges to the synchronized result only slowly (it leaves at z/rho = -0.19, 0.04, 0.13 for
// dt = 5e-7, 2.5e-7, 1.25e-7 s: an O(dt) error).
TEST(DemGroove, PaperMaterialFineSticksOnlyWithTheStandardScheme) {
  Groove g = paper_material_groove(20.0, 0.02);
  g.config.max_time_step_fraction = 0.25;  // 1e-6 s is 0.203 of the fine's Rayleigh time (0.45: 2e-6 s)
  const double rho = g.rho_m();
  const double t_r = rayleigh_time(g.fine_radius_m, g.material);
  std::printf("fine: r = %.4g m, Rayleigh time %.4g s; rho/R = %.3f < mu = 0.5 (self-locking wedge)\n",
              g.fine_radius_m, t_r, rho / g.big_radius_m);
  ASSERT_LT(rho / g.big_radius_m, g.material.friction);

  const GrooveRun sync = run_groove(g, TangentialScheme::synchronized, 1e-6, 120000, 10000, 100000, {});
  const GrooveRun standard = run_groove(g, TangentialScheme::standard, 1e-6, 200000, 10000, 150000, {});
  g.config.max_time_step_fraction = 0.45;
  const GrooveRun sync_coarse = run_groove(g, TangentialScheme::synchronized, 2e-6, 60000, 5000, 45000, {});
  print(g, TangentialScheme::synchronized, 1e-6, sync);
  print(g, TangentialScheme::standard, 1e-6, standard);
  print(g, TangentialScheme::synchronized, 2e-6, sync_coarse);

  // Synchronized: off above the equator (measured z/rho = 0.198), before 0.12 s (0.1032 s).
  EXPECT_GT(sync.lost_s, 0.0);
  EXPECT_LT(sync.lost_s, 0.12);
  EXPECT_GT(sync.lost_z_m / rho, 0.0);
  EXPECT_LT(sync.lost_z_m / rho, 0.5);
  // ... independent of dt: doubling it moves the loss by < 1e-4 s and 1e-3 rho (measured); 5x that.
  EXPECT_NEAR(sync_coarse.lost_s, sync.lost_s, 5e-4);
  EXPECT_NEAR(sync_coarse.lost_z_m / rho, sync.lost_z_m / rho, 5e-3);
  // Standard: touching both spheres for 0.2 s, round under the neck (measured min z/rho = -0.9999),
  // wedged: its overlap grew from the settled value (at 0.01 s) x6.8 by 0.15 s (x1.5 by 0.10 s),
  // while the synchronized one kept it (x0.96 at 0.10 s, just before leaving). Hertz: the
  // normal force grows as overlap^1.5, x18 here.
  EXPECT_LT(standard.lost_s, 0.0);
  EXPECT_LT(standard.min_z_in_contact_m / rho, -0.99);
  EXPECT_GT(standard.probe_overlap_m / standard.rest_overlap_m, 4.0);
  EXPECT_NEAR(sync.probe_overlap_m / sync.rest_overlap_m, 1.0, 0.2);
}

// The same material at D/d = 6.5 (the fine of the throat study): rho/R = 0.576 > mu = 0.5, so the
// wedge cannot lock and no tangential force, however accumulated, can hold the fine. Both schemes
// let it go, within 1 ms and 0.03 rho of each other (measured t = 0.0917 / 0.0919 s,
// z/rho = 0.483 / 0.475; rigid rolling 0.43). This is why a groove test at this ratio shows no
// difference between the schemes.
TEST(DemGroove, NoStickingWhereTheWedgeCannotLock) {
  Groove g = paper_material_groove(6.5, 0.02);
  g.config.max_time_step_fraction = 0.35;  // 5e-6 s is 0.33 of the fine's Rayleigh time
  const double rho = g.rho_m();
  ASSERT_GT(rho / g.big_radius_m, g.material.friction);
  const double dt = 5e-6;
  const GrooveRun sync = run_groove(g, TangentialScheme::synchronized, dt, 24000, 2000, 16000, {});
  const GrooveRun standard = run_groove(g, TangentialScheme::standard, dt, 24000, 2000, 16000, {});
  print(g, TangentialScheme::synchronized, dt, sync);
  print(g, TangentialScheme::standard, dt, standard);
  for (const GrooveRun* r : {&sync, &standard}) {
    EXPECT_GT(r->lost_s, 0.0);
    EXPECT_LT(r->lost_s, 0.1);
    EXPECT_GT(r->lost_z_m / rho, 0.3);
    EXPECT_LT(r->lost_z_m / rho, 0.6);
  }
  EXPECT_NEAR(standard.lost_s, sync.lost_s, 1e-3);
  EXPECT_NEAR(standard.lost_z_m / rho, sync.lost_z_m / rho, 0.03);
}
