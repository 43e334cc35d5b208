// The fines engine against the general DEM engine: the same bed (frozen) and the same fines
// (touching the bed and the floor, not each other) through dem::Simulation and through
// percolation::FinesEngine give the same trajectories. The engine promises more than a
// tolerance: the same arithmetic in the same order, so every position, velocity and angular
// velocity is equal (==; only the sign of an exactly zero velocity component may differ).
//
// Bed: the 600 lowest spheres of the LIGGGHTS settled bed (tests/data/liggghts/bed.data: D =
// 5 mm, 10D x 10D periodic in x and y, a floor at z = 0), about five layers. 150 fines of
// R = 6.5 (between the trapping and passing regimes) released at rest in a layer [top, top + D],
// so that within 20,000 steps (0.1 s) they hit the bed, bounce, roll, get trapped and reach the
// floor: every branch of the engine (free flight, lookups, contacts starting and ending, the
// floor as a wall, fixed points and cycles) is crossed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <numeric>
#include <vector>

#include "poresift/bed/cell_list.hpp"
#include "poresift/dem/simulation.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/percolation/fines_engine.hpp"

namespace {

using namespace poresift;

constexpr double kDt = 5e-6;
constexpr std::size_t kBedSpheres = 300;
constexpr std::size_t kFines = 200;
constexpr int kChunks = 30;  // of 2000 steps: 0.3 s
const std::filesystem::path kBedData = std::filesystem::path(PORESIFT_TEST_DATA_DIR) / "liggghts/bed.data";

bed::Bed lowest_spheres(std::size_t n) {
  const bed::Bed all = io::read_bed(kBedData);
  std::vector<std::size_t> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return all.position[a].z < all.position[b].z; });
  order.resize(n);
  std::sort(order.begin(), order.end());  // keep the file's order
  bed::Bed b;
  b.box = all.box;
  b.reference_diameter_m = all.reference_diameter();
  for (const std::size_t i : order) b.add(all.id[i], all.type[i], all.position[i], all.radius[i]);
  return b;
}

struct Case {
  bed::Bed bed;
  std::vector<percolation::Fine> fines;
};

Case make_case(std::size_t n_bed, std::size_t n_fines, double size_ratio) {
  Case c;
  c.bed = lowest_spheres(n_bed);
  double top = 0.0;
  for (std::size_t i = 0; i < c.bed.size(); ++i) top = std::max(top, c.bed.position[i].z + c.bed.radius[i]);
  const double d = c.bed.reference_diameter();
  const percolation::ReleaseLayer layer{top, top + d, 20250101};
  const std::vector<double> radii(n_fines, 0.5 * d / size_ratio);
  c.fines = percolation::release_fines(c.bed.box, layer, radii);
  return c;
}

dem::Simulation make_dem(const Case& c, contact::TangentialScheme scheme, bool limit_force, int threads,
                         const contact::LawParameters& law = contact::HertzMindlinLaw::Parameters{}) {
  dem::Particles p;
  const std::uint32_t bed_group = p.groups.add({"bed", true});
  const std::uint32_t fine_group = p.groups.add({"fines", false});
  p.groups.exclude(fine_group, fine_group);
  const contact::Material m = percolation::paper_material;
  for (std::size_t i = 0; i < c.bed.size(); ++i)
    p.add(c.bed.position[i], c.bed.radius[i], dem::sphere_mass(c.bed.radius[i], m.density_kg_m3), 0, bed_group);
  for (const auto& f : c.fines)
    p.add(f.position_m, f.radius_m, dem::sphere_mass(f.radius_m, m.density_kg_m3), 0, fine_group, f.velocity_m_s,
          f.angular_velocity_rad_s);
  dem::SimulationConfig cfg;
  cfg.dt_s = kDt;
  cfg.gravity_m_s2 = {0.0, 0.0, -9.81};
  cfg.scheme = scheme;
  cfg.limit_force = limit_force;
  cfg.law = law;
  cfg.skin_m = 0.5e-3;
  cfg.max_time_step_fraction = 0.5;  // the fines engine's guard (fines_engine.hpp)
  cfg.threads = threads;
  return dem::Simulation(std::move(p), {m}, {dem::fixed_wall(2, true, 0.0)}, c.bed.box, cfg);
}

struct EngineOptions {
  contact::TangentialScheme scheme = contact::TangentialScheme::synchronized;
  bool limit_force = false;
  bool freeze = true;       // fixed points and cycles (exact)
  std::size_t rest = 4000;  // at rest for good (positions exact); 0: off
  contact::LawParameters law = contact::HertzMindlinLaw::Parameters{};
};

percolation::FinesEngine make_engine(const Case& c, const EngineOptions& o, int threads) {
  percolation::EngineConfig cfg;
  cfg.dt_s = kDt;
  cfg.scheme = o.scheme;
  cfg.law = o.law;
  cfg.limit_force = o.limit_force;
  cfg.floor_mode = percolation::FloorMode::wall;
  cfg.floor_z_m = 0.0;
  cfg.threads = threads;
  cfg.freeze_fixed_points = o.freeze;
  cfg.rest_window_steps = o.rest;
  cfg.block_size = 32;  // several blocks even for 200 fines
  return percolation::FinesEngine(c.bed, c.fines, cfg);
}

struct Mismatch {
  std::size_t count = 0;          // fines whose state differs (resting ones: whose position differs)
  std::size_t resting = 0;
  double max_position_m = 0.0;
  double max_velocity_m_s = 0.0;
  double max_resting_velocity_m_s = 0.0;
  double max_resting_angular_velocity_rad_s = 0.0;
};

Mismatch compare(const dem::Simulation& sim, const percolation::FinesEngine& engine, std::size_t n_bed) {
  Mismatch m;
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < engine.size(); ++i) {
    const percolation::FineState f = engine.fine(i);
    const std::size_t k = n_bed + i;
    const double dx = norm(bed::minimum_image(engine.index().box(), f.position_m - p.position_m[k]));
    const double dv = norm(f.velocity_m_s - p.velocity_m_s[k]);
    const double dw = norm(f.angular_velocity_rad_s - p.angular_velocity_rad_s[k]);
    m.max_position_m = std::max(m.max_position_m, dx);
    if (f.status == percolation::FineStatus::resting) {
      ++m.resting;
      if (!(f.position_m == p.position_m[k])) ++m.count;
      m.max_resting_velocity_m_s = std::max(m.max_resting_velocity_m_s, dv);
      m.max_resting_angular_velocity_rad_s = std::max(m.max_resting_angular_velocity_rad_s, dw);
      continue;
    }
    m.max_velocity_m_s = std::max(m.max_velocity_m_s, dv);
    if (!(f.position_m == p.position_m[k] && f.velocity_m_s == p.velocity_m_s[k] &&
          f.angular_velocity_rad_s == p.angular_velocity_rad_s[k]))
      ++m.count;
  }
  return m;
}

struct Outcome {
  std::size_t frozen = 0, resting = 0, floor = 0, entered = 0;
  std::uint64_t pair_laws = 0;
};

// Runs both for chunks x 2000 steps and checks after each chunk: every fine's state equal, but a
// resting one's: its position equal, its velocities within round-off.
Outcome expect_same_trajectories(double size_ratio, const EngineOptions& o, int chunks = kChunks) {
  const Case c = make_case(kBedSpheres, kFines, size_ratio);
  dem::Simulation sim = make_dem(c, o.scheme, o.limit_force, 1, o.law);
  percolation::FinesEngine engine = make_engine(c, o, 2);
  Outcome out;
  for (int chunk = 0; chunk < chunks; ++chunk) {
    sim.run(2000);
    engine.run(2000);
    const Mismatch m = compare(sim, engine, c.bed.size());
    EXPECT_EQ(m.count, 0u) << "after " << engine.step_count() << " steps: max |dx| " << m.max_position_m
                           << " m, max |dv| " << m.max_velocity_m_s << " m/s";
    EXPECT_LT(m.max_resting_velocity_m_s, 1e-12);
    EXPECT_LT(m.max_resting_angular_velocity_rad_s, 1e-8);
    if (m.count != 0) return out;
  }
  for (std::size_t i = 0; i < engine.size(); ++i) {
    const auto f = engine.fine(i);
    out.entered += f.entry_step >= 0;
    out.frozen += f.status == percolation::FineStatus::frozen;
    out.resting += f.status == percolation::FineStatus::resting;
    out.floor += f.first_exit_step >= 0;
  }
  out.pair_laws = engine.counters().pair_evaluations;
  EXPECT_EQ(out.entered, engine.size());
  std::printf("R = %.2f: %zu fines over %zu steps: %zu frozen (fixed points, cycles), %zu at rest, %zu reached the floor; "
              "%llu pair laws, %llu lookups\n",
              size_ratio, engine.size(), engine.step_count(), out.frozen, out.resting, out.floor,
              static_cast<unsigned long long>(out.pair_laws), static_cast<unsigned long long>(engine.counters().rescans));
  return out;
}

// The trapping side of the threshold, synchronized history (the engine's default), limit_force
// off (LIGGGHTS's default): every state identical, including the reconstructed states of fines
// frozen in cycles.
TEST(PercolationVsDem, SynchronizedSameTrajectories) {
  EngineOptions o;
  o.rest = 0;
  const Outcome out = expect_same_trajectories(6.0, o);
  EXPECT_GT(out.pair_laws, 500000u);
  EXPECT_GT(out.frozen, 0u);
}

TEST(PercolationVsDem, StandardSameTrajectories) {
  EngineOptions o;
  o.scheme = contact::TangentialScheme::standard;
  o.rest = 0;
  const Outcome out = expect_same_trajectories(6.5, o);
  EXPECT_GT(out.pair_laws, 300000u);
}

// Passing fines reach the floor (a wall here, as in the LIGGGHTS deck) and bounce and roll on it.
TEST(PercolationVsDem, FloorSameTrajectories) {
  EngineOptions o;
  o.rest = 0;
  const Outcome out = expect_same_trajectories(9.0, o);
  EXPECT_GT(out.floor, kFines / 4);
}

// The engines take any registered contact law (contact/laws.hpp) and agree on it exactly: the
// linear spring-dashpot and Hooke with viscous damping (k_n = 2000 N/m: the fines' contact time
// pi sqrt(m/k_n) is about 11 steps of 5 us), limit_force on and off.
TEST(PercolationVsDem, EveryRegisteredLawSameTrajectories) {
  const contact::LawParameters laws[] = {
      contact::LinearLaw::Parameters{.normal_stiffness_n_m = 2e3},
      contact::HookeViscousLaw::Parameters{.normal_stiffness_n_m = 2e3, .normal_damping_n_s_m = 0.02}};
  for (const auto& law : laws) {
    for (const bool limit_force : {false, true}) {
      EngineOptions o;
      o.rest = 0;
      o.law = law;
      o.limit_force = limit_force;
      const Outcome out = expect_same_trajectories(6.5, o, 10);  // 20,000 steps
      EXPECT_GT(out.pair_laws, 3000u) << contact::law_name(law);  // the fines did reach the bed
    }
  }
}

// The engine's defaults: fines at rest for good are no longer integrated. Their positions stay
// exactly those of the DEM's trajectory; their velocities differ by round-off only.
TEST(PercolationVsDem, AtRestKeepsThePositions) {
  const Outcome out = expect_same_trajectories(6.0, EngineOptions{});
  EXPECT_GT(out.resting, 0u);
}

// limit_force on (poresift's default). dem::Simulation runs these contacts through its vectorised
// contact_batch (simd::Variants) and the fines engine through its own kernels; both
// files are compiled with -ffp-contract=off (CMakeLists.txt), so neither contracts a*b + c into an
// FMA, and every variant does the same IEEE operations in the same order: the trajectories are
// equal, bit for bit, as in the tests above.
TEST(PercolationVsDem, LimitForceGivesTheSameTrajectories) {
  const Case c = make_case(kBedSpheres, kFines, 6.5);
  EngineOptions o;
  o.limit_force = true;
  o.rest = 0;
  dem::Simulation sim = make_dem(c, o.scheme, true, 1);
  percolation::FinesEngine engine = make_engine(c, o, 2);
  for (int chunk = 0; chunk < 5; ++chunk) {
    sim.run(2000);
    engine.run(2000);
    const Mismatch m = compare(sim, engine, c.bed.size());
    EXPECT_EQ(m.count, 0u) << "after " << engine.step_count() << " steps: max |dx| " << m.max_position_m
                           << " m, max |dv| " << m.max_velocity_m_s << " m/s";
    EXPECT_EQ(m.max_position_m, 0.0) << "after " << engine.step_count() << " steps";
  }
  EXPECT_GT(engine.counters().pair_evaluations, 2000u);
}

}  // namespace
