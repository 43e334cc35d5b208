// The fines engine's pieces: the bed index's promise, the release, free flight against the DEM's
// arithmetic by hand, independence of threads / blocks / vector width, save and load, the
// time-step guard, the floor modes, and the statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "poresift/bed/cell_list.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/timestep.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/percolation/bed_index.hpp"
#include "poresift/percolation/fines_engine.hpp"
#include "poresift/percolation/statistics.hpp"
#include "lattice_bed.hpp"

namespace {

using namespace poresift;
using percolation::FineStatus;

using test_support::lattice_bed;

double top_of(const bed::Bed& b) {
  double top = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) top = std::max(top, b.position[i].z + b.radius[i]);
  return top;
}

TEST(PercolationBedIndex, UnlistedSpheresKeepTheirDistance) {
  const bed::Bed b = lattice_bed();
  const double rf = 0.5e-3, skin = 1e-3;
  const percolation::BedIndex index(b, rf, skin, 1.5e-3);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0.0, b.box.hi.x), uz(0.0, top_of(b) + 5e-3);
  std::size_t checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 p{ux(rng), ux(rng), uz(rng)};
    const auto q = index.query(p);
    ASSERT_GE(q.unlisted_clearance_m, skin);
    // Brute force: every sphere not listed is at least r_b + r_f + clearance away.
    for (std::size_t s = 0; s < b.size(); ++s) {
      if (std::find(q.candidates.begin(), q.candidates.end(), s) != q.candidates.end()) continue;
      const double dist = norm(bed::minimum_image(b.box, p - index.positions()[s]));
      ASSERT_GE(dist, b.radius[s] + rf + q.unlisted_clearance_m - 1e-12) << "sphere " << s << " at trial " << trial;
      ++checked;
    }
    ASSERT_TRUE(std::is_sorted(q.candidates.begin(), q.candidates.end()));
  }
  EXPECT_GT(checked, 100000u);
  EXPECT_GT(index.mean_candidates(), 0.0);
}

TEST(PercolationBedIndex, RefusesABedNotPeriodicInXAndY) {
  bed::Bed b = lattice_bed();
  b.box.periodic = {false, false, false};
  EXPECT_THROW(percolation::BedIndex(b, 1e-4, 1e-3, 1e-3), std::invalid_argument);
}

TEST(PercolationRelease, InTheLayerAndTheSameForEachFine) {
  const bed::Bed b = lattice_bed();
  const percolation::ReleaseLayer layer{0.02, 0.03, 99};
  const std::vector<double> radii(500, 4e-4);
  const auto fines = percolation::release_fines(b.box, layer, radii);
  for (const auto& f : fines) {
    EXPECT_GE(f.position_m.x, b.box.lo.x);
    EXPECT_LT(f.position_m.x, b.box.hi.x);
    EXPECT_GE(f.position_m.z, layer.z_lo_m + f.radius_m);
    EXPECT_LE(f.position_m.z, layer.z_hi_m - f.radius_m);
    EXPECT_EQ(f.velocity_m_s, Vec3{});
  }
  // Fine i's point depends on (seed, i) only: a shorter list is a prefix.
  const auto fewer = percolation::release_fines(b.box, layer, std::vector<double>(10, 4e-4));
  for (std::size_t i = 0; i < fewer.size(); ++i) EXPECT_EQ(fewer[i].position_m, fines[i].position_m);
  const auto other = percolation::release_fines(b.box, {0.02, 0.03, 100}, radii);
  EXPECT_NE(other[0].position_m, fines[0].position_m);
}

percolation::EngineConfig config(int threads = 1) {
  percolation::EngineConfig c;
  c.threads = threads;
  c.block_size = 16;
  return c;
}

// Free fall far above the bed: the engine, which skips every test for thousands of steps, lands
// on exactly the state of the DEM's velocity-Verlet arithmetic written out by hand.
TEST(PercolationEngine, FreeFlightSkippingEqualsStepping) {
  const bed::Bed b = lattice_bed();
  std::vector<percolation::Fine> fines;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int i = 0; i < 40; ++i)
    fines.push_back({{0.0007 * i + 0.0005, 0.0006 * i + 0.0003, 0.15}, 3e-4, {u(rng), u(rng), u(rng)}, {u(rng), 0.0, 0.0}});
  percolation::FinesEngine engine(b, fines, config());
  const std::size_t steps = 20000;  // 0.1 s: falls 5 cm, crosses the periodic sides
  engine.run(steps);
  const double dt = 5e-6, half = 0.5 * dt;
  const Vec3 g{0.0, 0.0, -9.81};
  for (std::size_t i = 0; i < fines.size(); ++i) {
    Vec3 x = fines[i].position_m, v = fines[i].velocity_m_s, w = fines[i].angular_velocity_rad_s;
    const double m = dem::sphere_mass(fines[i].radius_m, 2500.0);
    const double c = half * (1.0 / m);
    const Vec3 f = m * g;
    const Vec3 t{};
    const double ci = half * (1.0 / dem::solid_sphere_inertia(m, fines[i].radius_m));
    for (std::size_t s = 0; s < steps; ++s) {  // dem::Simulation::step for one free sphere
      v += c * f;
      w += ci * t;
      x += dt * v;
      for (double* coord : {&x.x, &x.y}) {
        const double len = b.box.hi.x;
        if (*coord >= len) *coord -= len;
        else if (*coord < 0.0) *coord += len;
        if (*coord >= len) *coord = 0.0;
      }
      v += c * f;
      w += ci * t;
    }
    const auto s = engine.fine(i);
    EXPECT_EQ(s.position_m, x) << "fine " << i;
    EXPECT_EQ(s.velocity_m_s, v) << "fine " << i;
    EXPECT_EQ(s.angular_velocity_rad_s, w) << "fine " << i;
  }
  // ... having looked at almost none of the 800,000 fine-steps.
  EXPECT_LT(engine.counters().rescans, 2000u);
  EXPECT_EQ(engine.counters().fine_steps, steps * fines.size());
}

struct SmallCase {
  bed::Bed bed;
  std::vector<percolation::Fine> fines;
};

SmallCase small_case(std::size_t n = 120, double R = 6.5) {
  SmallCase c;
  c.bed = lattice_bed();
  const double top = top_of(c.bed);
  c.fines = percolation::release_fines(c.bed.box, {top, top + 5e-3, 5}, std::vector<double>(n, 2.5e-3 / R));
  return c;
}

TEST(PercolationEngine, IndependentOfThreadsBlocksAndVectorWidth) {
  const SmallCase c = small_case();
  auto run = [&](int threads, std::size_t block, percolation::Vectorization v) {
    percolation::EngineConfig cfg = config(threads);
    cfg.block_size = block;
    cfg.vectorization = v;
    cfg.floor_mode = percolation::FloorMode::wall;
    percolation::FinesEngine e(c.bed, c.fines, cfg);
    e.run(15000);
    return e.save_state();
  };
  const auto reference = run(1, 16, percolation::Vectorization::baseline);
  EXPECT_EQ(run(2, 16, percolation::Vectorization::baseline), reference);
  EXPECT_EQ(run(2, 7, percolation::Vectorization::baseline), reference);
  EXPECT_EQ(run(1, 128, percolation::Vectorization::automatic), reference);
  EXPECT_EQ(run(2, 32, percolation::Vectorization::automatic), reference);
  // Each instruction set by name (simd/isa.hpp), where the processor has it; refused where not.
  for (const auto v : {percolation::Vectorization::avx2, percolation::Vectorization::avx512}) {
    if (simd::supported(v))
      EXPECT_EQ(run(2, 16, v), reference) << simd::isa_name(v);
    else
      EXPECT_THROW(run(1, 16, v), std::invalid_argument) << simd::isa_name(v);
  }
}

// A population split into shares (what each MPI rank holds, percolation/run.hpp), each share an
// engine of its own with the population's numbering and radii: the shares' states joined are the
// whole engine's state, byte for byte (so every fine is stepped as in the whole, reentries
// included), and any other split of that state continues it bit for bit.
TEST(PercolationEngine, SharesOfThePopulationJoinIntoTheWhole) {
  // R = 9 fines through a three-layer lattice reach the floor (FloorModes) and reenter.
  SmallCase c = small_case(90, 9.0);
  for (std::size_t i = 0; i < c.fines.size(); ++i) c.fines[i].radius_m *= 1.0 + 0.002 * static_cast<double>(i % 7);
  percolation::EngineConfig cfg = config(1);
  cfg.floor_mode = percolation::FloorMode::reenter;
  const double top = top_of(c.bed);
  cfg.release = {top, top + 5e-3, 5};
  percolation::FinesEngine whole(c.bed, c.fines, cfg);
  whole.run(30000);
  double small = 1.0, large = 0.0;
  for (const auto& f : c.fines) small = std::min(small, f.radius_m), large = std::max(large, f.radius_m);
  const auto shares_of = [&](std::vector<std::size_t> cuts, const std::vector<std::uint8_t>* from, std::size_t steps) {
    std::vector<std::vector<std::uint8_t>> states;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      percolation::EngineConfig share = cfg;
      share.first_fine = cuts[k];
      share.population_min_radius_m = small;
      share.population_max_radius_m = large;
      const std::vector<percolation::Fine> fines(c.fines.begin() + static_cast<std::ptrdiff_t>(cuts[k]),
                                                 c.fines.begin() + static_cast<std::ptrdiff_t>(cuts[k + 1]));
      percolation::FinesEngine e(c.bed, fines, share);
      if (from) e.load_state(percolation::FinesEngine::share_of_state(*from, cuts[k], cuts[k + 1] - cuts[k]));
      e.run(steps);
      states.push_back(e.save_state());
    }
    return percolation::FinesEngine::join_states(states);
  };
  EXPECT_EQ(shares_of({0, 30, 90}, nullptr, 30000), whole.save_state());
  const std::vector<std::uint8_t> at_30000 = whole.save_state();
  whole.run(30000);
  EXPECT_EQ(shares_of({0, 11, 50, 90}, &at_30000, 30000), whole.save_state());
  EXPECT_GT(whole.counters().fine_steps, 0u);
  std::size_t passes = 0;
  for (const auto& f : whole.fines()) passes += f.passes;
  EXPECT_GT(passes, 0u) << "no fine reentered: the release streams of the shares were not tested";
  // Shares that do not fit are refused.
  EXPECT_THROW(percolation::FinesEngine::share_of_state(at_30000, 80, 20), std::invalid_argument);
  EXPECT_THROW(percolation::FinesEngine::join_states({}), std::invalid_argument);
}

TEST(PercolationEngine, SavedStateContinuesBitForBit) {
  const SmallCase c = small_case();
  percolation::FinesEngine a(c.bed, c.fines, config(2));
  a.run(6000);
  const auto saved = a.save_state();
  a.run(6000);
  percolation::FinesEngine b(c.bed, c.fines, config(1));
  b.load_state(saved);
  EXPECT_EQ(b.step_count(), 6000u);
  b.run(6000);
  EXPECT_EQ(b.save_state(), a.save_state());
  // Bytes of another case are refused.
  percolation::FinesEngine other(c.bed, small_case(30).fines, config(1));
  EXPECT_THROW(other.load_state(saved), std::invalid_argument);
  EXPECT_THROW(other.load_state(std::vector<std::uint8_t>(10, 0)), std::invalid_argument);
}

TEST(PercolationEngine, TimeStepGuard) {
  const SmallCase c = small_case(10, 7.0);
  percolation::EngineConfig cfg = config();
  cfg.dt_s = 1e-5;  // 0.71 of the Rayleigh time of R = 7 fines
  try {
    percolation::FinesEngine e(c.bed, c.fines, cfg);
    FAIL() << "dt = 1e-5 s was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Rayleigh"), std::string::npos) << e.what();
  }
  cfg.dt_s = 5e-6;  // the paper's: 0.355 of it, allowed (0.5)
  percolation::FinesEngine e(c.bed, c.fines, cfg);
  EXPECT_NEAR(e.time_step_report().rayleigh_fraction, 0.3547, 1e-3);
  EXPECT_GT(e.time_step_report().steps_per_contact_1m_s, 5.0);
}

// A spring law's guard is its contact time (contact::ContactLaw::time_step_basis), not the Rayleigh
// time, as in dem::Simulation: above max_rayleigh_fraction of it the engine refuses, naming it.
TEST(PercolationEngine, TimeStepGuardAsksTheLaw) {
  const SmallCase c = small_case(10, 7.0);
  const double r = c.fines[0].radius_m;
  const double m = dem::sphere_mass(r, percolation::EngineConfig{}.fine_material.density_kg_m3);
  const double k_n = 1e4;
  const double t_c = dem::linear_contact_time(m, k_n);  // 2.2e-5 s: the bound is 0.5 t_c = 1.1e-5 s
  const contact::LawParameters laws[] = {contact::LinearLaw::Parameters{k_n},
                                         contact::HookeViscousLaw::Parameters{k_n, 0.01}};
  for (const contact::LawParameters& law : laws) {
    const auto law_name = [](const auto& q) { return contact::law_of<std::decay_t<decltype(q)>>::name; };
    const auto time_name = [](const auto& q) { return contact::law_of<std::decay_t<decltype(q)>>::contact_time_name; };
    const std::string name(std::visit(law_name, law));
    const std::string contact_time(std::visit(time_name, law));
    percolation::EngineConfig cfg = config();
    cfg.law = law;
    cfg.dt_s = 1.2 * 0.5 * t_c;
    try {
      percolation::FinesEngine e(c.bed, c.fines, cfg);
      FAIL() << name << ": dt = " << cfg.dt_s << " s was accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(contact_time), std::string::npos) << what;
      EXPECT_EQ(what.find("Rayleigh"), std::string::npos) << what;
      EXPECT_NE(what.find("largest safe value"), std::string::npos) << what;
    }
    // Below the bound it runs, though dt is then 0.65 of the fines' Rayleigh time (which the
    // Rayleigh basis would refuse above 0.5).
    cfg.dt_s = 0.85 * 0.5 * t_c;
    percolation::FinesEngine e(c.bed, c.fines, cfg);
    const percolation::TimeStepReport& t = e.time_step_report();
    EXPECT_EQ(t.basis, contact::TimeStepBasis::contact_time) << name;
    EXPECT_DOUBLE_EQ(t.contact_time_s, t_c) << name;
    EXPECT_EQ(t.contact_time_name, contact_time) << name;
    EXPECT_DOUBLE_EQ(t.largest_safe_dt_s, 0.5 * t_c) << name;
    EXPECT_NEAR(t.basis_fraction, 0.425, 1e-12) << name;
    EXPECT_GT(t.rayleigh_fraction, 0.5) << name;
    e.run(200);
    EXPECT_EQ(e.step_count(), 200u);
  }
  // Hertz-Mindlin's basis stays the Rayleigh time.
  percolation::EngineConfig cfg = config();
  cfg.dt_s = 5e-6;
  percolation::FinesEngine e(c.bed, c.fines, cfg);
  EXPECT_EQ(e.time_step_report().basis, contact::TimeStepBasis::rayleigh);
  EXPECT_EQ(e.time_step_report().basis_fraction, e.time_step_report().rayleigh_fraction);
  EXPECT_EQ(e.time_step_report().largest_safe_dt_s, 0.5 * e.time_step_report().rayleigh_time_s);
}

TEST(PercolationEngine, FloorModes) {
  // R = 9 fines through a three-layer lattice reach the floor.
  const SmallCase c = small_case(100, 9.0);
  auto run = [&](percolation::FloorMode mode) {
    percolation::EngineConfig cfg = config(2);
    cfg.floor_mode = mode;
    const double top = top_of(c.bed);
    cfg.release = {top, top + 5e-3, 5};
    percolation::FinesEngine e(c.bed, c.fines, cfg);
    e.run(60000);
    return e.fines();
  };
  std::size_t removed = 0, reentered = 0, on_floor = 0;
  for (const auto& f : run(percolation::FloorMode::remove)) {
    if (f.status == FineStatus::passed) {
      ++removed;
      EXPECT_GE(f.first_exit_step, f.entry_step);
      EXPECT_EQ(f.passes, 1u);
    } else {
      EXPECT_LT(f.first_exit_step, 0);
    }
  }
  for (const auto& f : run(percolation::FloorMode::reenter)) {
    EXPECT_NE(f.status, FineStatus::passed);
    if (f.passes > 0) ++reentered;
  }
  for (const auto& f : run(percolation::FloorMode::wall)) {
    EXPECT_NE(f.status, FineStatus::passed);
    if (f.first_exit_step >= 0) ++on_floor;
    EXPECT_GT(f.position_m.z, 0.0);
  }
  EXPECT_GT(removed, 10u);
  EXPECT_EQ(reentered, removed);  // the same fines reach the floor first (the same trajectories until then)
  EXPECT_EQ(on_floor, removed);
}

TEST(PercolationEngine, RefusesBadInput) {
  const SmallCase c = small_case(5);
  percolation::EngineConfig cfg = config();
  EXPECT_THROW(percolation::FinesEngine(c.bed, {}, cfg), std::invalid_argument);
  auto bad = c.fines;
  bad[0].radius_m = -1.0;
  EXPECT_THROW(percolation::FinesEngine(c.bed, bad, cfg), std::invalid_argument);
  bad = c.fines;
  bad[1].position_m.z = -0.01;  // below the floor
  EXPECT_THROW(percolation::FinesEngine(c.bed, bad, cfg), std::invalid_argument);
  cfg.fine_material.poisson_ratio = 0.7;
  EXPECT_THROW(percolation::FinesEngine(c.bed, c.fines, cfg), std::invalid_argument);
}

// The yardstick of the arithmetic limit: a time per evaluation that is positive and plausible
// (a Hertz-Mindlin contact is ~100 flops and a square root: between 0.1 ns and 1 us on any
// x86-64), and nonsense refused.
TEST(PercolationEngine, ContactLawMicrobenchmark) {
  const percolation::EngineConfig cfg;
  const double s = percolation::contact_law_seconds_per_evaluation(cfg, 2.5e-3, 2.5e-3 / 6.0, 256, 20);
  EXPECT_GT(s, 1e-10);
  EXPECT_LT(s, 1e-6);
  EXPECT_THROW(percolation::contact_law_seconds_per_evaluation(cfg, 2.5e-3, 4e-4, 0, 20), std::invalid_argument);
  EXPECT_THROW(percolation::contact_law_seconds_per_evaluation(cfg, 2.5e-3, -4e-4, 16, 20), std::invalid_argument);
}

// ---- statistics ----

std::vector<percolation::FineState> at_depths(const std::vector<double>& depths_over_D, double top, double D) {
  std::vector<percolation::FineState> v(depths_over_D.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i].position_m = {0.01, 0.01, top - depths_over_D[i] * D};
    v[i].radius_m = 1e-4;
    v[i].entry_step = 0;
  }
  return v;
}

TEST(PercolationStatistics, FitsTellNormalFromLogNormal) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> normal_depths, lognormal_depths;
  for (int i = 0; i < 4000; ++i) {
    normal_depths.push_back(8.0 + 1.5 * gauss(rng));
    lognormal_depths.push_back(std::exp(0.8 + 0.6 * gauss(rng)));
  }
  const double D = 5e-3, top = 0.1;
  const auto n = percolation::depth_distribution(at_depths(normal_depths, top, D), top, D, 1.0);
  EXPECT_STREQ(n.preferred, "normal");
  EXPECT_NEAR(n.normal.mu, 8.0, 0.1);
  EXPECT_NEAR(n.normal.sigma, 1.5, 0.1);
  const auto l = percolation::depth_distribution(at_depths(lognormal_depths, top, D), top, D, 1.0);
  EXPECT_STREQ(l.preferred, "log_normal");
  EXPECT_NEAR(l.log_normal.mu, 0.8, 0.05);
  EXPECT_NEAR(l.log_normal.sigma, 0.6, 0.05);
  EXPECT_LT(l.log_normal.ks, l.normal.ks);
  std::size_t total = 0;
  for (auto k : l.count) total += k;
  EXPECT_EQ(total, 4000u);
}

TEST(PercolationStatistics, TrappedMeansStillOverTheWindow) {
  const bed::Bed b = lattice_bed();
  const double D = 5e-3, top = 0.02;
  percolation::PercolationRecorder rec(3, b.box, D, top, 0.0, 0.01, {0.05, 0.01});
  auto fines = at_depths({2.0, 3.0, 4.0}, top, D);
  fines[2].entry_step = -1;  // never entered: not trapped whatever it does
  for (int k = 0; k <= 10; ++k) {
    fines[0].position_m.x = 0.01 + 1e-6 * k;  // rattles by 1 um: trapped
    fines[1].position_m.z -= 1e-4;            // sinks 0.1 mm per sample: not
    rec.sample(0.01 * k, fines);
    if (k < 5) {
      EXPECT_EQ(rec.series().back().trapped, 0u) << "before a whole window";
    }
  }
  EXPECT_TRUE(rec.trapped(0));
  EXPECT_FALSE(rec.trapped(1));
  EXPECT_FALSE(rec.trapped(2));
  EXPECT_NEAR(rec.series().back().trapped_fraction, 1.0 / 3.0, 1e-12);
  // Across a periodic side the displacement is the minimum image.
  percolation::PercolationRecorder wrap(1, b.box, D, top, 0.0, 0.01, {0.05, 0.01});
  auto one = at_depths({2.0}, top, D);
  for (int k = 0; k <= 6; ++k) {
    one[0].position_m.x = (k % 2) ? 1e-7 : b.box.hi.x - 1e-7;
    wrap.sample(0.01 * k, one);
  }
  EXPECT_TRUE(wrap.trapped(0));
}

TEST(PercolationStatistics, Velocities) {
  const bed::Bed b = lattice_bed();
  const double D = 5e-3, top = 0.02, dt = 5e-6;
  percolation::PercolationRecorder rec(2, b.box, D, top, 0.0, 0.01);
  auto fines = at_depths({1.0, 2.0}, top, D);
  fines[0].status = FineStatus::passed;
  fines[0].entry_step = 1000;
  fines[0].first_exit_step = 41000;  // 0.2 s through 20 mm - r
  fines[1].entry_step = 0;
  rec.sample(0.5, fines);
  const auto v = rec.velocities(fines, dt);
  ASSERT_TRUE(v.mean_percolation_velocity_m_s.has_value());
  EXPECT_NEAR(*v.mean_percolation_velocity_m_s, (top - 1e-4) / 0.2, 1e-12);
  EXPECT_NEAR(*v.mean_transit_time_s, 0.2, 1e-12);
  ASSERT_TRUE(v.mean_descent_velocity_m_s.has_value());
  EXPECT_NEAR(*v.mean_descent_velocity_m_s, 2.0 * D / 0.5, 1e-12);
}

}  // namespace
