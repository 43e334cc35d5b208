// Conservation in the DEM engine: elastic (e = 1), frictionless (mu = 0) Hertz spheres in a fully
// periodic box without gravity. Velocity Verlet is symplectic, so the total energy
// KE (translational + rotational) + sum (8/15) E* sqrt(r*) delta^(5/2) should show bounded O(dt^2)
// fluctuations and no secular drift; the Hertz force is only C^1 at delta = 0 (F ~ delta^(3/2)),
// which leaves a small random-walk error per collision. Linear momentum is conserved to round-off
// because each pair's force enters i and j with opposite signs from the same stored number.
// The results are bit-identical for 1 and 2 OpenMP threads (simulation.hpp: per-pair arrays,
// fixed-order per-particle sums).
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <random>
#include <vector>

#include "poresift/bed/cell_list.hpp"
#include "poresift/dem/simulation.hpp"

using namespace poresift;
using namespace poresift::dem;

namespace {

const contact::Material elastic_frictionless{5e7, 0.4, 1.0, 0.0, 2500.0};

// n non-overlapping spheres of radius r at packing fraction phi (random sequential addition),
// with Gaussian velocities of zero total momentum.
Particles random_gas(std::size_t n, double r, double phi, double speed_m_s, std::uint64_t seed, bed::Box& box) {
  const double volume = static_cast<double>(n) * 4.0 / 3.0 * std::acos(-1.0) * r * r * r / phi;
  const double side = std::cbrt(volume);
  box = bed::Box{{0, 0, 0}, {side, side, side}, {true, true, true}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  std::normal_distribution<double> g(0.0, speed_m_s);
  Particles p;
  std::vector<Vec3> placed;
  while (placed.size() < n) {
    const Vec3 c{u(rng), u(rng), u(rng)};
    bool ok = true;
    for (const Vec3& q : placed) {
      if (norm2(bed::minimum_image(box, q - c)) < 4.0 * r * r * 1.0001) {
        ok = false;
        break;
      }
    }
    if (ok) placed.push_back(c);
  }
  const double m = sphere_mass(r, elastic_frictionless.density_kg_m3);
  Vec3 mean{};
  for (const Vec3& c : placed) {
    const Vec3 v{g(rng), g(rng), g(rng)};
    mean += v;
    p.add(c, r, m, 0, 0, v);
  }
  mean *= 1.0 / static_cast<double>(n);
  for (auto& v : p.velocity_m_s) v -= mean;
  return p;
}

SimulationConfig gas_config(double dt) {
  SimulationConfig c;
  c.dt_s = dt;
  c.skin_m = 0.0003;
  c.limit_force = false;  // e = 1: no damping, the clamp never acts anyway
  return c;
}

}  // namespace

TEST(DemConservation, EnergyAndMomentumOverHundredThousandSteps) {
  bed::Box box;
  const double r = 0.001;
  Particles p = random_gas(400, r, 0.30, 0.5, 424242, box);
  const double dt = 0.025 * rayleigh_time(r, elastic_frictionless);  // ~1e-6 s: ~120 steps per contact
  Simulation sim(p, {elastic_frictionless}, {}, box, gas_config(dt));
  const double e0 = sim.kinetic_energy().total() + sim.elastic_energy();
  double scale_p = 0.0;  // sum m |v|: the momentum scale for round-off
  for (std::size_t i = 0; i < p.size(); ++i) scale_p += p.mass_kg[i] * norm(p.velocity_m_s[i]);
  double max_rel = 0.0, last_rel = 0.0;
  std::size_t max_contacts = 0;
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(100000, [&](const Simulation& s) {
    const double e = s.kinetic_energy().total() + s.elastic_energy();
    last_rel = (e - e0) / e0;
    max_rel = std::max(max_rel, std::abs(last_rel));
    max_contacts = std::max(max_contacts, s.contact_statistics().pair_contacts);
  }, 500);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double p_rel = norm(sim.momentum()) / scale_p;
  std::printf("energy: max |dE/E0| = %.3e, final dE/E0 = %.3e; momentum |P|/sum m|v| = %.3e; contacts up to %zu; "
              "%zu rebuilds; %.3g particle-steps/s\n",
              max_rel, last_rel, p_rel, max_contacts, sim.neighbor_list().build_count(),
              400.0 * 1e5 / seconds);
  // Bound: velocity Verlet's energy error is O((omega dt)^2) per contact. Measured on this gas
  // over 0.1 s: max |dE/E0| = 3.4e-4, 2.8e-5, 7.3e-6 at dt = 0.1, 0.05, 0.025 T_R, i.e. ~dt^2 (an
  // integrator error, not a drift from the scheme). 5e-5 allows ~7x the value at this dt and
  // still fails for any O(dt) error such as a misplaced half-kick (> 1e-3).
  EXPECT_LT(max_rel, 5e-5);
  EXPECT_GT(max_contacts, 10u);  // the gas does collide
  EXPECT_LT(p_rel, 1e-12);       // round-off: 1e5 steps x 1e-16
}

namespace {

// 2600 rough spheres of a gas, 600 steps on each of these thread counts, every sort_period steps
// re-sorted (dem::Simulation's spatial order).
std::vector<Particles> gas_on_threads(std::size_t sort_period, std::initializer_list<int> teams) {
  bed::Box box;
  const double r = 0.001;
  // Above the engine's 2048-item threshold for parallel loops, so that two threads really run.
  Particles p = random_gas(2600, r, 0.35, 0.5, 77, box);
  const double dt = 0.05 * rayleigh_time(r, elastic_frictionless);
  std::vector<Particles> out;
  for (const int threads : teams) {
    omp_set_num_threads(threads);
    contact::Material rough = elastic_frictionless;
    rough.friction = 0.5;  // exercise the tangential history too
    rough.restitution = 0.7;
    SimulationConfig c = gas_config(dt);
    c.spatial_sort_period_steps = sort_period;
    Simulation sim(p, {rough}, {}, box, c);
    sim.run(600);
    out.push_back(sim.particles());
  }
  omp_set_num_threads(omp_get_num_procs());
  return out;
}

void expect_bit_identical(const std::vector<Particles>& out) {
  ASSERT_EQ(out[0].size(), out[1].size());
  for (std::size_t i = 0; i < out[0].size(); ++i) {
    ASSERT_EQ(out[0].position_m[i], out[1].position_m[i]) << i;
    ASSERT_EQ(out[0].velocity_m_s[i], out[1].velocity_m_s[i]) << i;
    ASSERT_EQ(out[0].angular_velocity_rad_s[i], out[1].angular_velocity_rad_s[i]) << i;
  }
}

}  // namespace

TEST(DemConservation, BitIdenticalWithOneAndTwoThreads) {
  expect_bit_identical(gas_on_threads(SimulationConfig{}.spatial_sort_period_steps, {1, 2}));
}

// The same, re-sorting every 50 steps: the order is a function of the state, not of the team.
TEST(DemConservation, BitIdenticalWithOneAndTwoThreadsWhileResorting) {
  expect_bit_identical(gas_on_threads(50, {1, 2}));
}

// A team of three (more threads than this machine's cores is fine for the property): the middle
// thread's particles have pairs evaluated twice with both neighbours' ranges.
TEST(DemConservation, BitIdenticalWithOneAndThreeThreads) {
  expect_bit_identical(gas_on_threads(50, {1, 3}));
}
