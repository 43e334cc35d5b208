// Packed-bed generation end to end (packing/settling.hpp, packing/compression.hpp), on small beds:
//  * a settled bed reaches a static state with mean overlap < 0.1 % D and a random-packing phi,
//    the same bed for 1 and 2 threads, and an interrupted run resumes to a static bed;
//  * two settling protocols (the recipes settled-w0.2 and settled-w0.2-protocol-b) give the same
//    throat statistics, within the bed-to-bed variation of one protocol;
//  * a compressed LS bed's sigma_zz from the contacts (Love-Weber) matches the servo's P, its
//    mean overlap follows the Hertz force-balance estimate and the (P/E)^(2/3) scaling, FIRE and
//    the dashpots reach the same state, and a target mean overlap is found.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>

#include "poresift/packing/compression.hpp"
#include "poresift/packing/ls_growth.hpp"
#include "poresift/packing/settling.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/study/throat_study.hpp"

using namespace poresift;

namespace {

packing::SettlingOptions small_settling(std::size_t n) {
  packing::SettlingOptions o = packing::with_particles(packing::SettlingOptions{}, n);
  o.threads = 1;
  return o;
}

// One LS packing of 400 spheres (D = 4 mm, 16 D x 16 D scaled), shared by the compression tests.
const bed::Bed& ls_packing() {
  static const std::unique_ptr<bed::Bed> packing = [] {
    const packing::CompressionOptions o = packing::with_particles(packing::CompressionOptions{}, 400);
    packing::LsOptions ls;
    ls.relative_diameters.assign(o.particles, 1.0);
    ls.box = packing::box_for_packing_fraction(ls.relative_diameters, {4e-3, o.side_over_D, 0.64, true});
    ls.growth_rate = 1e-2;
    ls.seed = 3;
    ls.output_reference_diameter_m = 4e-3;
    return std::make_unique<bed::Bed>(packing::generate_ls_packing(ls).bed);
  }();
  return *packing;
}

packing::CompressionOptions small_compression(double E, double P) {
  packing::CompressionOptions o = packing::with_particles(packing::CompressionOptions{}, 400);
  o.material.youngs_modulus_pa = E;
  o.pressure_pa = P;
  o.threads = 1;
  return o;
}

}  // namespace

TEST(BedSettlingValidation, SmallBedIsStaticWithTinyOverlaps) {
  const packing::ProtocolResult r = packing::settle_bed(small_settling(600));
  ASSERT_TRUE(r.completed);
  ASSERT_EQ(r.stages.size(), 2u);
  for (const auto& s : r.stages) EXPECT_TRUE(s.final_check.passed) << s.name;
  const packing::BedSummary& s = r.summary;
  EXPECT_EQ(s.n_particles, 600u);
  EXPECT_LT(s.mean_overlap_over_D, 1e-3);  // the paper's bound
  EXPECT_LT(s.max_overlap_over_D, 1e-3);
  EXPECT_GT(s.mean_overlap_over_D, 0.0);
  // A random packing of equal spheres of low friction (mu = 0.04): between random loose and
  // random close packing (the paper's 0.624 at 15,000 spheres; a 600-sphere bed's bulk is thin).
  EXPECT_GT(s.packing_fraction, 0.58);
  EXPECT_LT(s.packing_fraction, 0.645);
  EXPECT_GT(s.coordination, 4.0);
  EXPECT_GT(s.height_over_D, 5.0);
  EXPECT_TRUE(std::isnan(s.wall_pressure_pa));
  // Static: the load-bearing spheres have no kinetic energy to speak of, and the bed carries its
  // weight: sigma_zz V = sum m g z-extent ... at least positive, and about rho phi g H / 2.
  EXPECT_LT(r.stages.back().final_check.kinetic_energy_ratio, 1e-6);
  const double D = 5e-3, H = s.height_over_D * D;
  const double weight_stress = 2500.0 * s.packing_fraction * 9.81 * H / 2.0;
  EXPECT_NEAR(s.stress_pa[2][2], weight_stress, 0.25 * weight_stress);
  // The frozen bed: every sphere above the floor, none overlapping it by much.
  EXPECT_GE(bed::bed_bottom(r.bed), -1e-3 * D);
  EXPECT_TRUE(r.bed.velocity.empty());
}

TEST(BedSettlingValidation, SameSeedSameStateForOneAndTwoThreads) {
  // 600 spheres (>= 512 moving: the engine runs parallel), the first 3000 steps of the settling
  // stage: the protocol adds only serial, fixed-order work (checks, FIRE) to the engine, whose
  // results do not depend on the thread count. (The whole run is compared on a compressed bed
  // below; with 2 threads on a loaded 2-core machine each step's barriers cost more than the step.)
  packing::SettlingOptions o = small_settling(600);
  const auto until = [](std::size_t calls) {
    return [calls, n = std::size_t{0}](const packing::ProtocolProgress&) mutable { return ++n < calls; };
  };
  o.threads = 1;
  const packing::ProtocolResult a = packing::settle_bed(o, until(30));
  o.threads = 2;
  const packing::ProtocolResult b = packing::settle_bed(o, until(30));
  ASSERT_FALSE(a.completed);
  ASSERT_EQ(a.checkpoint.stage_steps, b.checkpoint.stage_steps);
  ASSERT_EQ(a.checkpoint.state.size(), b.checkpoint.state.size());
  for (std::size_t i = 0; i < a.checkpoint.state.size(); ++i) {
    ASSERT_EQ(a.checkpoint.state.position[i], b.checkpoint.state.position[i]) << i;
    ASSERT_EQ(a.checkpoint.state.velocity[i], b.checkpoint.state.velocity[i]) << i;
  }
  o.seed = 2;
  const packing::ProtocolResult c = packing::settle_bed(o, until(30));
  EXPECT_NE(a.checkpoint.state.position[0], c.checkpoint.state.position[0]);
}

TEST(BedSettlingValidation, InterruptedRunResumesBitForBit) {
  packing::SettlingOptions o = small_settling(300);
  const packing::ProtocolResult whole = packing::settle_bed(o);
  ASSERT_TRUE(whole.completed);
  for (const std::size_t stop_at : {40u, 160u}) {  // in the settling stage, in the FIRE stage
    SCOPED_TRACE(stop_at);
    std::size_t calls = 0;
    const packing::ProtocolResult stopped = packing::settle_bed(o, [&](const packing::ProtocolProgress& p) {
      EXPECT_GE(p.fraction, 0.0);
      EXPECT_LE(p.fraction, 1.0);
      return ++calls < stop_at;
    });
    ASSERT_FALSE(stopped.completed);
    EXPECT_GT(stopped.checkpoint.stage_steps, 0u);
    ASSERT_EQ(stopped.checkpoint.state.size(), 300u);
    EXPECT_EQ(stopped.checkpoint.state.velocity.size(), 300u);
    EXPECT_TRUE(stopped.checkpoint.dynamics.has_value());
    const packing::ProtocolResult resumed = packing::settle_bed(o, {}, &stopped.checkpoint);
    ASSERT_TRUE(resumed.completed);
    for (std::size_t i = 0; i < whole.bed.size(); ++i) ASSERT_EQ(resumed.bed.position[i], whole.bed.position[i]) << i;
    EXPECT_EQ(resumed.stages.back().steps, whole.stages.back().steps);
  }
  // A checkpoint of another run is refused.
  std::size_t calls = 0;
  const packing::ProtocolResult stopped = packing::settle_bed(o, [&](const packing::ProtocolProgress&) { return ++calls < 5; });
  o.seed = 99;
  EXPECT_THROW(packing::settle_bed(o, {}, &stopped.checkpoint), std::invalid_argument);
}

TEST(BedSettlingValidation, ThroatStatisticsDoNotDependOnTheProtocol) {
  // The requirement: the soft-settle-then-stiffen protocol is a numerical device, so the
  // bed it freezes, seen through its throats, must not depend on its parameters. Two shipped
  // recipes, scaled to 1500 spheres: A = settled-w0.2 (settle at k_n = 1e4 N/m damped, stiffen to
  // 2e5 with FIRE), B = settled-w0.2-protocol-b (5e3 damped, then 5e5 with FIRE). The yardstick is
  // the variation between two beds of protocol A that differ only in their seed (A2), plus the
  // binomial noise of P_p over the throats counted; a negative control (C: protocol A with
  // friction 0.3 instead of 0.04, a change that does loosen the bed) must exceed it, so that the
  // comparison can tell a different bed from the same one.
  const auto load = [](const char* name) {
    packing::BedRecipe c = io::read_bed_config(std::string(PORESIFT_SOURCE_DIR) + "/studies/beds/" + name);
    packing::set_particles(c, 1500);
    c.settling.threads = 1;
    return c.settling;
  };
  const packing::SettlingOptions a = load("settled-w0.2.toml");
  const packing::SettlingOptions b = load("settled-w0.2-protocol-b.toml");
  ASSERT_EQ(a.stages.size(), 2u);
  ASSERT_EQ(b.stages.size(), 2u);
  ASSERT_NE(a.stages[0].normal_stiffness_n_m, b.stages[0].normal_stiffness_n_m);
  ASSERT_NE(a.stages[1].normal_stiffness_n_m, b.stages[1].normal_stiffness_n_m);
  packing::SettlingOptions a2 = a;
  a2.seed = 2;
  packing::SettlingOptions c = a;
  c.material.friction = 0.3;

  struct Outcome {
    packing::BedSummary summary;
    study::ThroatStudy throats;
  };
  const auto make = [](const packing::SettlingOptions& o) {
    const packing::ProtocolResult r = packing::settle_bed(o);
    EXPECT_TRUE(r.completed);
    return Outcome{r.summary, study::run_throat_study(r.bed)};
  };
  const Outcome A = make(a), B = make(b), A2 = make(a2), C = make(c);
  for (const Outcome* x : {&A, &B}) {
    EXPECT_LT(x->summary.mean_overlap_over_D, 1e-3);
    EXPECT_LT(x->summary.max_overlap_over_D, 1e-3);
  }
  // The stiffer final spring of B leaves smaller overlaps: the overlaps are the protocol's, the
  // throats (below) are the bed's.
  EXPECT_LT(B.summary.mean_overlap_over_D, A.summary.mean_overlap_over_D);

  const double n_throats = static_cast<double>(std::min(A.throats.analysis.throats.size(), B.throats.analysis.throats.size()));
  ASSERT_GT(n_throats, 3000.0);
  bool control_differs = false;
  for (const double R : {6.0, 6.5, 7.0, 7.5, 8.0}) {
    SCOPED_TRACE(R);
    const double pa = A.throats.Pp_at(R), pb = B.throats.Pp_at(R);
    const double p = 0.5 * (pa + pb);
    const double binomial = std::sqrt(2.0 * p * (1.0 - p) / n_throats);
    const double tolerance = std::max(2.0 * std::abs(pa - A2.throats.Pp_at(R)), 4.0 * binomial);
    EXPECT_LE(std::abs(pa - pb), tolerance) << "P_p A " << pa << " B " << pb << " A2 " << A2.throats.Pp_at(R);
    if (std::abs(pa - C.throats.Pp_at(R)) > tolerance) control_differs = true;
  }
  EXPECT_TRUE(control_differs) << "the comparison cannot tell a looser bed (mu = 0.3) from the same one";
  // Where P_p reaches 0.999 and the bulk packing fraction, on the same yardstick.
  EXPECT_LE(std::abs(A.throats.R_at_Pp_0999 - B.throats.R_at_Pp_0999),
            std::max(2.0 * std::abs(A.throats.R_at_Pp_0999 - A2.throats.R_at_Pp_0999), 0.05));
  EXPECT_LE(std::abs(A.summary.packing_fraction - B.summary.packing_fraction),
            std::max(2.0 * std::abs(A.summary.packing_fraction - A2.summary.packing_fraction), 2e-3));
  std::cout << "[protocols] phi A " << A.summary.packing_fraction << " B " << B.summary.packing_fraction << " A2 "
            << A2.summary.packing_fraction << " C " << C.summary.packing_fraction << "; R(Pp=0.999) A "
            << A.throats.R_at_Pp_0999 << " B " << B.throats.R_at_Pp_0999 << " A2 " << A2.throats.R_at_Pp_0999 << " C "
            << C.throats.R_at_Pp_0999 << "; Pp(7) A " << A.throats.Pp_at(7.0) << " B " << B.throats.Pp_at(7.0) << " A2 "
            << A2.throats.Pp_at(7.0) << " C " << C.throats.Pp_at(7.0) << "; mean overlap A " << A.summary.mean_overlap_over_D
            << " B " << B.summary.mean_overlap_over_D << "\n";
}

TEST(BedCompressionValidation, StressFromContactsMatchesTheServo) {
  const packing::CompressionResult r = packing::compress_bed(small_compression(1e9, 1e3), {}, nullptr, &ls_packing());
  ASSERT_TRUE(r.protocol.completed);
  const packing::BedSummary& s = r.protocol.summary;
  EXPECT_TRUE(r.protocol.stages.back().final_check.passed);
  EXPECT_NEAR(s.wall_pressure_pa, 1e3, 1e3 * 1e-3);  // the servo's own tolerance
  // Love-Weber sigma_zz over the volume between the walls: within a few per cent of P (the wall
  // contacts' points lie delta/2 inside the walls, an O(delta/H) difference).
  EXPECT_NEAR(s.stress_pa[2][2], 1e3, 1e3 * 0.02);
  // Oedometric: the lateral stresses are smaller (K0 < 1), the shear stresses small.
  EXPECT_LT(s.stress_pa[0][0], s.stress_pa[2][2]);
  EXPECT_GT(s.stress_pa[0][0], 0.1 * s.stress_pa[2][2]);
  EXPECT_LT(std::abs(s.stress_pa[0][2]), 0.05 * s.stress_pa[2][2]);
  EXPECT_LT(r.protocol.stages.back().final_check.measures.unbalanced_force_ratio, 1e-4);
}

TEST(BedCompressionValidation, MeanOverlapFollowsTheForceBalanceEstimate) {
  // <f> = pi D^2 p / (z phi) with p = tr(sigma)/3, and Hertz: the mean overlap is that of the mean
  // force up to <f^(2/3)> / <f>^(2/3) < 1 (Jensen; ~0.9 for the exponential tail of granular
  // force networks).
  const packing::CompressionResult r = packing::compress_bed(small_compression(1e9, 1e3), {}, nullptr, &ls_packing());
  const double mean = r.protocol.summary.mean_overlap_over_D;
  EXPECT_GT(mean, 0.7 * r.force_balance_overlap_trace_over_D);
  EXPECT_LT(mean, 1.02 * r.force_balance_overlap_trace_over_D);
  // With P = sigma_zz (the brief's estimate) it is an upper bound, and far below the paper's 0.65 %.
  EXPECT_LT(mean, r.force_balance_overlap_over_D);
  EXPECT_LT(mean, 0.0065 / 20.0);
  // E/P alone sets delta/D, as (P/E)^(2/3): 8 x the pressure, 4 x the overlap.
  const packing::CompressionResult r8 = packing::compress_bed(small_compression(1e9, 8e3), {}, nullptr, &ls_packing());
  EXPECT_NEAR(r8.protocol.summary.mean_overlap_over_D / mean, 4.0, 0.2);
  const packing::CompressionResult same = packing::compress_bed(small_compression(8e9, 8e3), {}, nullptr, &ls_packing());
  EXPECT_NEAR(same.protocol.summary.mean_overlap_over_D / mean, 1.0, 0.03);
}

TEST(BedCompressionValidation, FireReachesTheDampedState) {
  packing::CompressionOptions o = small_compression(1e9, 1e3);
  const packing::CompressionResult fire = packing::compress_bed(o, {}, nullptr, &ls_packing());
  o.relaxation = packing::Relaxation::damped;
  o.material.restitution = 0.3;  // the paper's 0.8 rings for ~1e5 steps; the static state is the same
  const packing::CompressionResult damped = packing::compress_bed(o, {}, nullptr, &ls_packing());
  ASSERT_TRUE(damped.protocol.completed);
  const auto& a = fire.protocol.summary;
  const auto& b = damped.protocol.summary;
  EXPECT_NEAR(a.mean_overlap_over_D / b.mean_overlap_over_D, 1.0, 0.03);
  EXPECT_NEAR(a.stress_pa[2][2] / b.stress_pa[2][2], 1.0, 0.01);
  EXPECT_NEAR(a.packing_fraction, b.packing_fraction, 2e-3);
  EXPECT_LT(3 * fire.protocol.stages.back().steps, damped.protocol.stages.back().steps);
}

TEST(BedCompressionValidation, SameBedForOneAndTwoThreads) {
  // 600 spheres (>= 512: the engine runs parallel), the whole compression (LS growth is serial).
  packing::CompressionOptions o = packing::with_particles(packing::CompressionOptions{}, 600);
  packing::LsOptions ls;
  ls.relative_diameters.assign(o.particles, 1.0);
  ls.box = packing::box_for_packing_fraction(ls.relative_diameters, {4e-3, o.side_over_D, 0.64, true});
  ls.growth_rate = 3e-2;  // faster, jams a little lower (~0.63): immaterial here
  ls.seed = 5;
  ls.output_reference_diameter_m = 4e-3;
  const bed::Bed packing = packing::generate_ls_packing(ls).bed;
  o.threads = 1;
  const packing::CompressionResult a = packing::compress_bed(o, {}, nullptr, &packing);
  o.threads = 2;
  const packing::CompressionResult b = packing::compress_bed(o, {}, nullptr, &packing);
  ASSERT_TRUE(a.protocol.completed && b.protocol.completed);
  for (std::size_t i = 0; i < a.protocol.bed.size(); ++i) ASSERT_EQ(a.protocol.bed.position[i], b.protocol.bed.position[i]) << i;
  EXPECT_EQ(a.protocol.summary.stress_pa, b.protocol.summary.stress_pa);
}

TEST(BedCompressionValidation, TargetMeanOverlapIsFound) {
  packing::CompressionOptions o = small_compression(1e9, 0.0);
  o.target_mean_overlap = 2e-3;
  o.overlap_tolerance = 0.01;
  const packing::CompressionResult r = packing::compress_bed(o, {}, nullptr, &ls_packing());
  ASSERT_TRUE(r.protocol.completed);
  EXPECT_NEAR(r.protocol.summary.mean_overlap_over_D, 2e-3, 2e-5);
  EXPECT_GE(r.overlap_iterations, 1u);
  EXPECT_LE(r.overlap_iterations, 6u);
  EXPECT_NEAR(r.protocol.summary.wall_pressure_pa, r.pressure_pa, 2e-3 * r.pressure_pa);
}
