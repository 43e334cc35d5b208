// dem::Simulation gives the same bits on every instruction set its contact batch is compiled for
// (simd/isa.hpp: baseline, AVX2, AVX-512 with 512-bit vectors; automatic is one of them): a
// settling bed in a box of walls, a few hundred steps, with and without rolling resistance. An
// instruction set the processor lacks is skipped (and refused by the engine).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "poresift/dem/simulation.hpp"
#include "poresift/simd/isa.hpp"

using namespace poresift;
using namespace poresift::dem;

namespace {

struct Outcome {
  std::vector<Vec3> x, v, w, f, t;
  std::size_t pair_contacts = 0, wall_contacts = 0;
};

// A jittered cubic lattice of touching, spinning spheres (two sizes, two materials) in a box of
// five walls (floor and four sides), released under gravity.
Outcome settle(simd::Isa isa, bool rolling, contact::TangentialScheme scheme, contact::CoulombLimit limit,
               bool limit_force) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 0.001, side = 6 * 1.995 * r;
  contact::Material a{5e7, 0.3, 0.6, 0.5, 2500.0};
  contact::Material b{8e7, 0.25, 0.5, 0.3, 2600.0};
  if (rolling) {
    a.rolling_friction = 0.1;
    b.rolling_friction = 0.05;
  }
  Particles p;
  for (int ix = 0; ix < 6; ++ix)
    for (int iy = 0; iy < 6; ++iy)
      for (int iz = 0; iz < 5; ++iz) {
        const bool small = (ix + iy + iz) % 3 == 0;
        const double ri = r * (small ? 0.999 : 1.0 + 0.002 * u(rng));
        const Vec3 x{(ix + 0.5) * 1.995 * r + 1e-5 * u(rng), (iy + 0.5) * 1.995 * r + 1e-5 * u(rng),
                     ri + iz * 1.995 * r + 1e-5 * u(rng)};
        p.add(x, ri, sphere_mass(ri, small ? b.density_kg_m3 : a.density_kg_m3), small ? 1u : 0u, 0,
              {0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng)}, {20 * u(rng), 20 * u(rng), 20 * u(rng)});
      }
  const std::vector<Wall> walls{fixed_wall(2, true, 0.0, 0), fixed_wall(0, true, 0.0, 1), fixed_wall(0, false, side, 0),
                                fixed_wall(1, true, 0.0, 1), fixed_wall(1, false, side, 0)};
  SimulationConfig c;
  c.dt_s = 1e-6;
  c.skin_m = 0.0002;
  c.gravity_m_s2 = {0.0, 0.0, -9.81};
  c.scheme = scheme;
  c.coulomb_limit = limit;
  c.limit_force = limit_force;
  c.isa = isa;
  const bed::Box box{{0, 0, 0}, {side, side, 20 * r}, {false, false, false}};
  Simulation sim(p, {a, b}, walls, box, c);
  sim.run(400);
  Outcome o;
  const Particles& q = sim.particles();
  o.x = q.position_m;
  o.v = q.velocity_m_s;
  o.w = q.angular_velocity_rad_s;
  o.f = q.force_n;
  o.t = q.torque_n_m;
  const ContactStatistics s = sim.contact_statistics();
  o.pair_contacts = s.pair_contacts;
  o.wall_contacts = s.wall_contacts;
  return o;
}

bool available(simd::Isa isa) {
#if PORESIFT_SIMD_VARIANTS
  __builtin_cpu_init();
  if (isa == simd::Isa::avx512) return __builtin_cpu_supports("avx512f");
  if (isa == simd::Isa::avx2) return __builtin_cpu_supports("avx2");
  return true;
#else
  return isa == simd::Isa::baseline || isa == simd::Isa::automatic;
#endif
}

void expect_same_bits_on_every_isa(bool rolling, contact::TangentialScheme scheme, contact::CoulombLimit limit,
                                   bool limit_force = true) {
  const Outcome reference = settle(simd::Isa::baseline, rolling, scheme, limit, limit_force);
  EXPECT_GT(reference.pair_contacts, 100u);
  EXPECT_GT(reference.wall_contacts, 20u);
  for (const simd::Isa isa : {simd::Isa::avx2, simd::Isa::avx512, simd::Isa::automatic}) {
    const std::string name(simd::isa_name(isa));
    if (!available(isa)) {
      EXPECT_THROW(settle(isa, rolling, scheme, limit, limit_force), std::invalid_argument) << name;
      std::printf("skipped %s: this processor lacks it\n", name.c_str());
      continue;
    }
    const Outcome o = settle(isa, rolling, scheme, limit, limit_force);
    EXPECT_EQ(o.x, reference.x) << name;
    EXPECT_EQ(o.v, reference.v) << name;
    EXPECT_EQ(o.w, reference.w) << name;
    EXPECT_EQ(o.f, reference.f) << name;
    EXPECT_EQ(o.t, reference.t) << name;
    EXPECT_EQ(o.pair_contacts, reference.pair_contacts) << name;
  }
}

}  // namespace

TEST(DemIsa, SettlingInWallsIsBitIdenticalOnEveryInstructionSet) {
  expect_same_bits_on_every_isa(false, contact::TangentialScheme::synchronized, contact::CoulombLimit::spring_only);
}

TEST(DemIsa, SettlingWithRollingResistanceIsBitIdenticalOnEveryInstructionSet) {
  expect_same_bits_on_every_isa(true, contact::TangentialScheme::standard, contact::CoulombLimit::total_force);
}

// Attractive normal forces allowed (LIGGGHTS's default, limit_force = false): the same batch
// kernels, with the clamp compiled out.
TEST(DemIsa, AttractiveForcesAllowedIsBitIdenticalOnEveryInstructionSet) {
  expect_same_bits_on_every_isa(true, contact::TangentialScheme::synchronized, contact::CoulombLimit::spring_only, false);
}

TEST(DemIsa, NamesAndResolution) {
  EXPECT_EQ(simd::isa_name(simd::Isa::avx512), "avx512");
  EXPECT_EQ(simd::isa_name(simd::Isa::baseline), "baseline");
  EXPECT_EQ(simd::resolve(simd::Isa::automatic), simd::best_isa());
  EXPECT_EQ(simd::resolve(simd::Isa::baseline), simd::Isa::baseline);
  EXPECT_NE(simd::best_isa(), simd::Isa::automatic);
}
