// dem::Simulation: frozen particles never move, excluded groups never interact, Newton's third
// law holds pair by pair, blow-ups are caught with a clear message, setup errors are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "poresift/dem/simulation.hpp"

using namespace poresift;
using namespace poresift::dem;

namespace {

const contact::Material paper{5e7, 0.4, 0.8, 0.5, 2500.0};
constexpr double kR = 0.0025;  // bed sphere radius, m (D = 5 mm)

// A frozen square layer of touching bed spheres on z = kR, and mobile fines dropped on it.
Particles bed_and_fines(std::mt19937_64& rng, std::uint32_t& bed_group, std::uint32_t& fine_group) {
  Particles p;
  bed_group = p.groups.add({"bed", true});
  fine_group = p.groups.add({"fines", false});
  for (int ix = 0; ix < 6; ++ix)
    for (int iy = 0; iy < 6; ++iy)
      p.add({(ix + 0.5) * 2 * kR, (iy + 0.5) * 2 * kR, kR}, kR, sphere_mass(kR, 2500.0), 0, bed_group);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double rf = kR / 6.0;
  for (int f = 0; f < 40; ++f)
    p.add({0.03 * u(rng), 0.03 * u(rng), 2.0 * kR + 2.0 * rf + 0.002 * u(rng)}, rf, sphere_mass(rf, 2500.0), 0, fine_group);
  return p;
}

SimulationConfig settling_config() {
  SimulationConfig c;
  c.dt_s = 2e-6;
  c.gravity_m_s2 = {0.0, 0.0, -9.81};
  c.skin_m = 0.0004;
  return c;
}

}  // namespace

TEST(DemSimulation, FrozenParticlesNeverMove) {
  std::mt19937_64 rng(11);
  std::uint32_t bed = 0, fines = 0;
  Particles p = bed_and_fines(rng, bed, fines);
  p.velocity_m_s[0] = {1.0, 0.0, 0.0};  // ignored: frozen particles hold still
  const Particles start = p;
  bed::Box box{{0, 0, 0}, {0.03, 0.03, 0.1}, {true, true, false}};
  Simulation sim(p, {paper}, {fixed_wall(2, true, 0.0)}, box, settling_config());
  std::size_t bounced = 0;  // fines seen moving up: they hit the bed (or the floor below it)
  sim.run(20000, [&](const Simulation& s) {
    for (std::size_t i = 36; i < s.particles().size(); ++i) bounced += s.particles().velocity_m_s[i].z > 0.01;
  }, 100);
  for (std::size_t i = 0; i < 36; ++i) {
    EXPECT_EQ(sim.particles().position_m[i], start.position_m[i]) << i;
    EXPECT_EQ(sim.particles().velocity_m_s[i], Vec3{}) << i;
    EXPECT_EQ(sim.particles().angular_velocity_rad_s[i], Vec3{}) << i;
  }
  EXPECT_GT(bounced, 20u);
  // The fines moved.
  double moved = 0.0;
  for (std::size_t i = 36; i < p.size(); ++i) moved = std::max(moved, norm(sim.particles().position_m[i] - start.position_m[i]));
  EXPECT_GT(moved, 1e-3);
}

TEST(DemSimulation, ExcludedGroupsNeverInteract) {
  // Two overlapping spheres of a self-excluded group pass through each other untouched; one of
  // them then hits a sphere of another group, which does interact.
  Particles p;
  const std::uint32_t ghosts = p.groups.add({"ghosts", false});
  p.groups.exclude(ghosts, ghosts);
  const double r = 0.001, m = sphere_mass(r, 2500.0);
  p.add({0.010, 0.01, 0.01}, r, m, 0, ghosts, {0.5, 0, 0});
  p.add({0.0115, 0.01, 0.01}, r, m, 0, ghosts, {-0.5, 0, 0});  // overlapping by 0.5 mm
  p.add({0.020, 0.01, 0.01}, r, m, 0, 0);                       // at rest in ghost 0's path
  SimulationConfig c;
  c.dt_s = 1e-6;
  c.skin_m = 0.0002;
  bed::Box box{{0, 0, 0}, {0.03, 0.03, 0.03}, {true, true, true}};
  Simulation sim(p, {paper}, {}, box, c);
  EXPECT_EQ(sim.neighbor_list().find(0, 1), sim.neighbor_list().pair_count());
  sim.run(20000);
  // Ghost 1 never met anyone: unchanged velocity, bit for bit.
  EXPECT_EQ(sim.particles().velocity_m_s[1], (Vec3{-0.5, 0, 0}));
  // Ghost 0 hit sphere 2 and passed most of its momentum on (e = 0.8: 0.45 m/s).
  EXPECT_GT(sim.particles().velocity_m_s[2].x, 0.4);
  EXPECT_LT(sim.particles().velocity_m_s[0].x, 0.1);
}

TEST(DemSimulation, PairForcesObeyNewtonsThirdLaw) {
  std::mt19937_64 rng(5);
  std::uint32_t bed = 0, fines = 0;
  Particles p = bed_and_fines(rng, bed, fines);
  p.groups = GroupTable();  // all mobile, group 0 only
  for (auto& g : p.group) g = 0;
  bed::Box box{{0, 0, 0}, {0.03, 0.03, 0.1}, {true, true, false}};
  SimulationConfig c = settling_config();
  c.gravity_m_s2 = {};
  // Give everyone random velocities; no walls, no gravity: total momentum is conserved.
  std::normal_distribution<double> n01(0.0, 0.2);
  for (auto& v : p.velocity_m_s) v = {n01(rng), n01(rng), n01(rng)};
  Simulation sim(p, {paper}, {}, box, c);
  const Vec3 p0 = sim.momentum();
  sim.run(3000);
  const Vec3 p1 = sim.momentum();
  EXPECT_LT(norm(p1 - p0), 1e-12 * (1.0 + norm(p0)));
  EXPECT_GT(sim.neighbor_list().build_count(), 1u);
}

TEST(DemSimulation, BlowUpDetectedOnTooLargeTimeStep) {
  // A dense, overlapping random cluster with dt = 2 Rayleigh times (the guard switched off).
  std::mt19937_64 rng(1234);
  Particles p;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = 0.001;
  for (int i = 0; i < 200; ++i)
    p.add({0.012 * u(rng), 0.012 * u(rng), 0.012 * u(rng)}, r, sphere_mass(r, 2500.0), 0, 0,
          {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
  SimulationConfig c;
  c.skin_m = 0.0002;
  c.dt_s = 2.0 * rayleigh_time(r, paper);
  c.max_time_step_fraction = std::numeric_limits<double>::infinity();
  c.blowup_window_steps = 50;
  bed::Box box{{0, 0, 0}, {0.012, 0.012, 0.012}, {true, true, true}};
  Simulation sim(p, {paper}, {}, box, c);
  try {
    sim.run(20000);
    FAIL() << "no blow-up detected";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("blew up at step"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("largest safe value"), std::string::npos) << msg;
    std::printf("blow-up message: %s\n", msg.c_str());
  }
}

TEST(DemSimulation, RefusesBadSetup) {
  Particles p;
  p.add({0.01, 0.01, 0.01}, 0.001, sphere_mass(0.001, 2500.0), 3);  // no material 3
  SimulationConfig c;
  c.dt_s = 1e-6;
  c.skin_m = 0.0002;
  bed::Box box{{0, 0, 0}, {0.03, 0.03, 0.03}, {true, true, true}};
  EXPECT_THROW(Simulation(p, {paper}, {}, box, c), std::invalid_argument);
  p.material[0] = 0;
  EXPECT_NO_THROW(Simulation(p, {paper}, {}, box, c));
  EXPECT_THROW(Simulation(p, {paper}, {fixed_wall(2, true, 0.0)}, box, c), std::invalid_argument);  // periodic z
  bed::Box tiny{{0, 0, 0}, {0.003, 0.03, 0.03}, {true, true, true}};
  EXPECT_THROW(Simulation(p, {paper}, {}, tiny, c), std::invalid_argument);  // L/2 < 2 r + skin
  c.skin_m = 0.0;
  EXPECT_THROW(Simulation(p, {paper}, {}, box, c), std::invalid_argument);
}

TEST(DemSimulation, LoveWeberStressOfASphereBetweenWallsIsThePressure) {
  // One sphere squeezed between a floor and a ceiling (overlap delta with each) in a periodic x-y
  // box: the Love-Weber sum of its two wall contacts is sigma_zz = 2 F (r - delta/2) / V with
  // V = A H, H = 2 r - 2 delta the wall gap. The contact point (r - delta/2 from the centre,
  // contact_geometry.hpp) lies delta/2 inside each wall, so sigma_zz = (F/A)(1 + delta/H): the
  // pressure to O(delta/D).
  Particles p;
  const double r = 0.001, delta = 2e-6;
  p.add({0.002, 0.002, r - delta}, r, sphere_mass(r, 2500.0), 0);
  SimulationConfig c;
  c.dt_s = 1e-6;
  c.skin_m = 0.0002;
  bed::Box box{{0, 0, 0}, {0.005, 0.005, 0.01}, {true, true, false}};
  Simulation sim(p, {paper}, {fixed_wall(2, true, 0.0), fixed_wall(2, false, 2 * r - 2 * delta)}, box, c);
  const double f = sim.wall_force(0).z;  // pushed down onto the floor
  EXPECT_LT(f, 0.0);
  EXPECT_NEAR(sim.wall_force(1).z, -f, 1e-12 * std::abs(f));
  EXPECT_NEAR(sim.bounded_volume(), 0.005 * 0.005 * (2 * r - 2 * delta), 1e-18);
  const Tensor3 s = sim.love_weber_stress();
  const double h = 2 * r - 2 * delta;
  EXPECT_NEAR(s[2][2], -f / (0.005 * 0.005) * (1 + delta / h), 1e-9 * std::abs(f) / 2.5e-5);
  EXPECT_NEAR(s[0][0], 0.0, 1e-12);
}

TEST(DemSimulation, RestoredStateContinuesBitForBit) {
  // Fines settling onto a frozen layer and a floor: springs on pairs and on the wall. Run A for
  // 30000 steps; run B for 15000, rebuild from B's particles and dynamic_state() (what a
  // checkpoint holds), run 15000 more: the same bits as A. Without the state (zero springs,
  // forces recomputed from full-step velocities) the runs differ, which shows the test can fail.
  std::mt19937_64 rng(7);
  std::uint32_t bed_group = 0, fine_group = 0;
  const Particles start = bed_and_fines(rng, bed_group, fine_group);
  const bed::Box box{{0, 0, -0.01}, {0.03, 0.03, 0.03}, {true, true, false}};
  const std::vector<Wall> floor{fixed_wall(2, true, kR - 0.0001)};
  const SimulationConfig c = settling_config();
  Simulation a(start, {paper}, floor, box, c);
  a.run(30000);
  Simulation b(start, {paper}, floor, box, c);
  b.run(15000);
  const DynamicState st = b.dynamic_state();
  ASSERT_FALSE(st.pair_histories.empty());
  ASSERT_EQ(st.step, 15000u);
  Simulation resumed(b.particles(), {paper}, floor, box, c);
  resumed.restore(st);
  EXPECT_EQ(resumed.step_count(), 15000u);
  resumed.run(15000);
  Simulation naive(b.particles(), {paper}, floor, box, c);
  naive.run(15000);
  bool naive_differs = false;
  for (std::size_t i = 0; i < start.size(); ++i) {
    EXPECT_EQ(resumed.particles().position_m[i], a.particles().position_m[i]) << "particle " << i;
    EXPECT_EQ(resumed.particles().velocity_m_s[i], a.particles().velocity_m_s[i]) << "particle " << i;
    naive_differs = naive_differs || !(naive.particles().velocity_m_s[i] == a.particles().velocity_m_s[i]);
  }
  EXPECT_TRUE(naive_differs);
  // A state that does not fit is refused.
  DynamicState wrong = st;
  wrong.force_n.pop_back();
  EXPECT_THROW(resumed.restore(wrong), std::invalid_argument);
  wrong = st;
  wrong.pair_histories.push_back({0, 35, {1e-9, 0, 0}});  // two far-apart bed spheres
  EXPECT_THROW(resumed.restore(wrong), std::invalid_argument);
}

TEST(DemSimulation, VelocitiesAndServoTargetCanBeSetBetweenSteps) {
  // A sphere at rest in free space given a velocity between steps moves with it; a servo's
  // target pressure can be changed; a fixed wall has none.
  Particles p;
  p.add({0.0, 0.0, 0.0}, kR, sphere_mass(kR, 2500.0), 0);
  SimulationConfig c;
  c.dt_s = 1e-5;
  c.skin_m = 0.0005;
  const bed::Box box{{-1, -1, -1}, {1, 1, 1}, {false, false, false}};
  Wall servo = fixed_wall(2, false, 0.5);
  servo.motion = WallMotion::servo;
  servo.servo = {100.0, 1e-6, 0.01, 0.0};
  Simulation sim(p, {paper}, {fixed_wall(2, true, -0.5), servo}, box, c);
  sim.velocities_m_s()[0] = {1.0, 0.0, 0.0};
  sim.run(10);
  EXPECT_NEAR(sim.particles().position_m[0].x, 10 * 1e-5, 1e-15);
  sim.set_servo_target_pressure(1, 250.0);
  EXPECT_EQ(sim.walls()[1].servo.target_pressure_pa, 250.0);
  EXPECT_THROW(sim.set_servo_target_pressure(0, 1.0), std::invalid_argument);
  EXPECT_THROW(sim.set_servo_target_pressure(1, -1.0), std::invalid_argument);
}

namespace {

// The dense spinning cluster of VectorisedContactBatchGivesTheScalarLawsBits: 125 touching,
// moving spheres.
Particles spinning_cluster(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  const double r = 0.001;
  for (int ix = 0; ix < 5; ++ix)
    for (int iy = 0; iy < 5; ++iy)
      for (int iz = 0; iz < 5; ++iz) {
        const Vec3 x{ix * 1.98 * r + 2e-5 * u(rng), iy * 1.98 * r + 2e-5 * u(rng), iz * 1.98 * r + 2e-5 * u(rng)};
        p.add(x, r * (1 + 0.01 * u(rng)), sphere_mass(r, 2500.0), 0, 0, {0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)},
              {10 * u(rng), 10 * u(rng), 10 * u(rng)});
      }
  return p;
}

}  // namespace

TEST(DemSimulation, VectorisedContactBatchGivesTheScalarLawsBits) {
  // One step of a dense, moving, spinning cluster with tangential springs already loaded
  // (restore()), against the same step written out here with the scalar contact functions
  // (compiled for the baseline ISA, without FMA): forces, torques, velocities and springs must
  // agree bit for bit. The engine runs the law vectorised (simd::Variants: avx512/avx2/baseline); a variant
  // that contracted a*b + c into an FMA, or reassociated, would fail this.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Particles p = spinning_cluster(rng);
  for (const auto scheme : {contact::TangentialScheme::synchronized, contact::TangentialScheme::standard}) {
    SimulationConfig c;
    c.dt_s = 2e-7;
    c.skin_m = 0.0002;
    c.scheme = scheme;
    c.gravity_m_s2 = {0, 0, -9.81};
    const bed::Box open{{-1, -1, -1}, {1, 1, 1}, {false, false, false}};
    Simulation sim(p, {paper}, {}, open, c);
    DynamicState st = sim.dynamic_state();
    const auto& nl = sim.neighbor_list();
    for (std::size_t k = 0; k < nl.pair_count(); ++k)
      st.pair_histories.push_back({nl.first()[k], nl.neighbors()[k], {1e-7 * u(rng), 1e-7 * u(rng), 1e-7 * u(rng)}});
    sim.restore(st);
    const Particles before = sim.particles();
    sim.step();

    // The same step by hand: half kick, drift, pair forces in (i, j) order, half kick.
    const std::size_t n = before.size();
    std::vector<Vec3> x(n), v(n), w(n), f(n), t(n);
    for (std::size_t i = 0; i < n; ++i) {
      v[i] = before.velocity_m_s[i] + (0.5 * c.dt_s / before.mass_kg[i]) * before.force_n[i];
      w[i] = before.angular_velocity_rad_s[i] + (0.5 * c.dt_s / before.inertia_kg_m2[i]) * before.torque_n_m[i];
      x[i] = before.position_m[i] + c.dt_s * v[i];
      f[i] = before.mass_kg[i] * c.gravity_m_s2;
    }
    const contact::HertzMindlinPair law = contact::make_hertz_mindlin_pair(paper, paper);
    std::size_t touching = 0;
    for (std::size_t q = 0; q < st.pair_histories.size(); ++q) {
      const std::uint32_t i = st.pair_histories[q].i, j = st.pair_histories[q].j;
      Vec3 xi = st.pair_histories[q].history_m;
      const Vec3 d = x[j] - x[i];
      if (norm2(d) >= (before.radius_m[i] + before.radius_m[j]) * (before.radius_m[i] + before.radius_m[j])) continue;
      ++touching;
      const contact::ContactGeometry g = contact::sphere_sphere_geometry(
          d, v[i] - v[j], w[i], w[j], before.radius_m[i], before.radius_m[j], scheme, c.dt_s,
          contact::effective_radius(before.radius_m[i], before.radius_m[j]),
          contact::effective_mass(before.mass_kg[i], before.mass_kg[j]));
      contact::update_tangential_history(xi, g.tangential_velocity_m_s, c.dt_s, g.velocity_normal, g.normal, scheme);
      const contact::ContactForces cf = contact::hertz_mindlin_force(law, g, xi);
      f[j] -= cf.force_on_i_n;
      t[j] += cf.torque_on_j_n_m;
      f[i] += cf.force_on_i_n;
      t[i] += cf.torque_on_i_n_m;
      const std::size_t k = sim.neighbor_list().find(i, j);
      ASSERT_LT(k, sim.neighbor_list().pair_count());
      EXPECT_EQ(sim.neighbor_list().history()[k], xi) << "pair " << i << "-" << j;
    }
    EXPECT_GT(touching, 200u);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(sim.particles().force_n[i], f[i]) << "particle " << i;
      EXPECT_EQ(sim.particles().torque_n_m[i], t[i]) << "particle " << i;
      EXPECT_EQ(sim.particles().velocity_m_s[i], v[i] + (0.5 * c.dt_s / before.mass_kg[i]) * f[i]) << "particle " << i;
    }
  }
}

TEST(DemSimulation, SpatialOrderChangesNoPhysicsAndStaysInside) {
  // The same cluster with loaded springs, stepped in the given order (no sort) and in the
  // engine's spatial order, which restore() first sets to the reverse of the given order and the
  // first step re-sorts (so that most pairs swap sides twice and their springs are renamed):
  // every public quantity, in the given order, agrees to round-off (the force sums run in another
  // order). A spring renamed without its sign flip would change the forces by ~1e-3 of their size.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Particles p = spinning_cluster(rng);
  const std::size_t n = p.size();
  SimulationConfig c;
  c.dt_s = 2e-7;
  c.skin_m = 0.0002;
  c.gravity_m_s2 = {0, 0, -9.81};
  const bed::Box open{{-1, -1, -1}, {1, 1, 1}, {false, false, false}};
  SimulationConfig plain_config = c;
  plain_config.spatial_sort_period_steps = 0;
  Simulation plain(p, {paper}, {}, open, plain_config);
  c.spatial_sort_min_particles = 0;
  c.spatial_sort_period_steps = 1;
  Simulation sorted(p, {paper}, {}, open, c);
  EXPECT_TRUE(plain.dynamic_state().order.empty());
  ASSERT_EQ(sorted.order().size(), n);

  // The given order's neighbour list is the same list.
  ASSERT_EQ(sorted.neighbor_list().pair_count(), plain.neighbor_list().pair_count());
  for (std::size_t k = 0; k < plain.neighbor_list().pair_count(); ++k) {
    ASSERT_EQ(sorted.neighbor_list().first()[k], plain.neighbor_list().first()[k]);
    ASSERT_EQ(sorted.neighbor_list().neighbors()[k], plain.neighbor_list().neighbors()[k]);
  }
  DynamicState st = plain.dynamic_state();
  const auto& nl = plain.neighbor_list();
  for (std::size_t k = 0; k < nl.pair_count(); ++k)
    st.pair_histories.push_back({nl.first()[k], nl.neighbors()[k], {1e-7 * u(rng), 1e-7 * u(rng), 1e-7 * u(rng)}});
  plain.restore(st);
  st.order.resize(n);
  for (std::size_t a = 0; a < n; ++a) st.order[a] = static_cast<std::uint32_t>(n - 1 - a);
  sorted.restore(st);
  ASSERT_EQ(std::vector<std::uint32_t>(sorted.order().begin(), sorted.order().end()), st.order);
  for (Simulation* s : {&plain, &sorted}) {
    s->velocities_m_s()[7] = {0.05, 0.0, 0.0};  // through the given order
    s->angular_velocities_rad_s()[9] = {0.0, 0.0, 40.0};
  }
  sorted.step();
  plain.step();
  EXPECT_NE(std::vector<std::uint32_t>(sorted.order().begin(), sorted.order().end()), st.order);
  double f_max = 0.0, t_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    f_max = std::max(f_max, norm(plain.particles().force_n[i]));
    t_max = std::max(t_max, norm(plain.particles().torque_n_m[i]));
  }
  const Particles& a = plain.particles();
  const Particles& b = sorted.particles();
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_LT(norm(a.force_n[i] - b.force_n[i]), 1e-12 * f_max) << i;
    EXPECT_LT(norm(a.torque_n_m[i] - b.torque_n_m[i]), 1e-12 * t_max) << i;
    EXPECT_LT(norm(a.position_m[i] - b.position_m[i]), 1e-18) << i;
    EXPECT_LT(norm(a.velocity_m_s[i] - b.velocity_m_s[i]), 1e-12) << i;
    EXPECT_LT(norm(a.angular_velocity_rad_s[i] - b.angular_velocity_rad_s[i]), 1e-9) << i;
  }
  EXPECT_GT(a.velocity_m_s[7].x, 0.04);
  const DynamicState sa = plain.dynamic_state(), sb = sorted.dynamic_state();
  ASSERT_EQ(sa.pair_histories.size(), sb.pair_histories.size());
  for (std::size_t q = 0; q < sa.pair_histories.size(); ++q) {
    ASSERT_EQ(sa.pair_histories[q].i, sb.pair_histories[q].i);
    ASSERT_EQ(sa.pair_histories[q].j, sb.pair_histories[q].j);
    EXPECT_LT(norm(sa.pair_histories[q].history_m - sb.pair_histories[q].history_m), 1e-18) << q;
  }
  // An order that is not a permutation is refused.
  DynamicState wrong = sb;
  wrong.order[0] = wrong.order[1];
  EXPECT_THROW(sorted.restore(wrong), std::invalid_argument);
  wrong.order.pop_back();
  EXPECT_THROW(sorted.restore(wrong), std::invalid_argument);
}

TEST(DemSimulation, SortedRunRestoresBitForBit) {
  // RestoredStateContinuesBitForBit with the spatial sort on (every 1000 steps, the fines sorted
  // behind the frozen layer): the resumed run takes the saved internal order and gives A's bits.
  std::mt19937_64 rng(7);
  std::uint32_t bed_group = 0, fine_group = 0;
  const Particles start = bed_and_fines(rng, bed_group, fine_group);
  const bed::Box box{{0, 0, -0.01}, {0.03, 0.03, 0.03}, {true, true, false}};
  const std::vector<Wall> floor{fixed_wall(2, true, kR - 0.0001)};
  SimulationConfig c = settling_config();
  c.spatial_sort_min_particles = 0;
  Simulation a(start, {paper}, floor, box, c);
  a.run(30000);
  Simulation b(start, {paper}, floor, box, c);
  b.run(15500);
  const DynamicState st = b.dynamic_state();
  ASSERT_EQ(st.order.size(), start.size());
  for (std::uint32_t i = 0; i < 36; ++i) EXPECT_EQ(st.order[i], i);  // the frozen layer first, as given
  Simulation resumed(b.particles(), {paper}, floor, box, c);
  resumed.restore(st);
  resumed.run(14500);
  for (std::size_t i = 0; i < start.size(); ++i) {
    EXPECT_EQ(resumed.particles().position_m[i], a.particles().position_m[i]) << "particle " << i;
    EXPECT_EQ(resumed.particles().velocity_m_s[i], a.particles().velocity_m_s[i]) << "particle " << i;
  }
}

TEST(DemSimulation, SortedClusterRestoresBitForBitAndNeedsItsOrder) {
  // The spinning cluster on a floor, re-sorted every 100 steps: 600 steps straight, or 350, a
  // checkpoint, 250 more: the same bits. Resumed without the saved order (in the given order
  // until the next sort) it differs: moving spheres touch moving spheres, so the order of the
  // force sums shows in the last bits and the order must be part of the state.
  std::mt19937_64 rng(11);
  const Particles p = spinning_cluster(rng);
  SimulationConfig c;
  c.dt_s = 2e-7;
  c.skin_m = 0.0002;
  c.gravity_m_s2 = {0, 0, -9.81};
  c.spatial_sort_min_particles = 0;
  c.spatial_sort_period_steps = 100;
  const bed::Box open{{-1, -1, -1}, {1, 1, 1}, {false, false, false}};
  const std::vector<Wall> floor{fixed_wall(2, true, -0.00099)};
  Simulation a(p, {paper}, floor, open, c);
  a.run(600);
  Simulation b(p, {paper}, floor, open, c);
  b.run(350);
  const DynamicState st = b.dynamic_state();
  ASSERT_FALSE(st.order.empty());
  Simulation resumed(b.particles(), {paper}, floor, open, c);
  resumed.restore(st);
  resumed.run(250);
  DynamicState unordered = st;
  unordered.order.clear();
  Simulation old(b.particles(), {paper}, floor, open, c);
  old.restore(unordered);
  old.run(250);
  bool old_differs = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(resumed.particles().position_m[i], a.particles().position_m[i]) << "particle " << i;
    EXPECT_EQ(resumed.particles().velocity_m_s[i], a.particles().velocity_m_s[i]) << "particle " << i;
    EXPECT_EQ(resumed.particles().angular_velocity_rad_s[i], a.particles().angular_velocity_rad_s[i]) << i;
    old_differs = old_differs || !(old.particles().velocity_m_s[i] == a.particles().velocity_m_s[i]);
  }
  EXPECT_TRUE(old_differs);
}
