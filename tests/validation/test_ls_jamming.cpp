// The Lubachevsky–Stillinger packer against the physics it must reproduce:
//  - the hard-sphere fluid's equation of state (Carnahan & Starling, J. Chem. Phys. 51 (1969)
//    635) when nothing grows, which checks the event loop and the virial pressure together;
//  - random close packing near 0.64 for slowly grown equal spheres in a periodic box (Skoge et
//    al., PRE 74 (2006) 041127), lower jamming densities for fast growth, higher ones for
//    polydisperse spheres;
//  - hard constraints that hold at every window: no overlaps, no sphere through a wall, zero total
//    momentum in a periodic box, the packing fraction computed from the bed itself;
//  - bit-for-bit determinism for a seed, and resuming from a state.
// Sizes are chosen so that the whole file runs in well under a minute on one core.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "poresift/bed/cell_list.hpp"
#include "poresift/packing/ls_growth.hpp"

using namespace poresift;
using namespace poresift::bed;
using namespace poresift::packing;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kD = 0.004;  // m, the paper's D (Sec. 3.2); the packer is scale-free

// A cube that holds n spheres of mean volume (pi/6) <d^3> D^3 at packing fraction 0.64, so that D
// ends close to kD.
LsOptions periodic_options(std::vector<double> relative_diameters, double growth_rate, std::uint64_t seed) {
  LsOptions o;
  double volume = 0.0;
  for (double d : relative_diameters) volume += kPi / 6.0 * std::pow(d * kD, 3);
  const double side = std::cbrt(volume / 0.64);
  o.box = {{0, 0, 0}, {side, side, side}, {true, true, true}};
  o.relative_diameters = std::move(relative_diameters);
  o.growth_rate = growth_rate;
  o.seed = seed;
  return o;
}

std::vector<double> uniform_diameters(std::size_t n, double half_width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(1.0 - half_width, 1.0 + half_width);
  std::vector<double> out(n);
  for (auto& x : out) x = d(rng);
  return out;
}

// min over pairs of (distance - r_i - r_j) / D: >= 0 without overlaps.
double min_pair_gap_over_d(const Bed& bed) {
  const double d = bed.reference_diameter();
  double gap = 1.0;
  for (const auto& p : CellList(bed, 1e-3 * d).pairs()) gap = std::min(gap, (std::sqrt(p.dist2) - p.radius_sum_m) / d);
  return gap;
}

// min over spheres and bounded axes of the gap to a wall, / D.
double min_wall_gap_over_d(const Bed& bed) {
  double gap = 1.0;
  for (std::size_t i = 0; i < bed.size(); ++i)
    for (int axis = 0; axis < 3; ++axis) {
      if (bed.box.periodic[static_cast<std::size_t>(axis)]) continue;
      const double x = coordinate(bed.position[i], axis);
      gap = std::min({gap, x - bed.radius[i] - coordinate(bed.box.lo, axis),
                      coordinate(bed.box.hi, axis) - x - bed.radius[i]});
    }
  return gap / bed.reference_diameter();
}

double packing_fraction_of(const Bed& bed) {
  double v = 0.0;
  for (double r : bed.radius) v += 4.0 / 3.0 * kPi * r * r * r;
  return v / bed.box.volume();
}

bool same_bits(const Bed& a, const Bed& b) {
  return a.size() == b.size() &&
         std::memcmp(a.position.data(), b.position.data(), a.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.radius.data(), b.radius.data(), a.size() * sizeof(double)) == 0;
}

// The mean contact number of the rigid backbone: contacts are gaps under contact_gap D; spheres
// with fewer than 4 contacts (rattlers, which cannot be held in 3D by fewer) are removed, and the
// contacts of what remains are counted again, until nothing changes.
double backbone_contact_number(const Bed& bed, double contact_gap, double& rattler_fraction) {
  const double d = bed.reference_diameter();
  std::vector<std::pair<std::size_t, std::size_t>> contacts;
  for (const auto& p : CellList(bed, contact_gap * d).pairs())
    if (std::sqrt(p.dist2) - p.radius_sum_m < contact_gap * d) contacts.emplace_back(p.i, p.j);
  std::vector<bool> rattler(bed.size(), false);
  std::vector<int> z(bed.size());
  for (bool changed = true; changed;) {
    std::fill(z.begin(), z.end(), 0);
    for (auto [i, j] : contacts)
      if (!rattler[i] && !rattler[j]) ++z[i], ++z[j];
    changed = false;
    for (std::size_t i = 0; i < bed.size(); ++i)
      if (!rattler[i] && z[i] < 4) rattler[i] = changed = true;
  }
  double sum = 0.0;
  std::size_t backbone = 0;
  for (std::size_t i = 0; i < bed.size(); ++i)
    if (!rattler[i]) sum += z[i], ++backbone;
  rattler_fraction = 1.0 - static_cast<double>(backbone) / static_cast<double>(bed.size());
  return backbone ? sum / static_cast<double>(backbone) : 0.0;
}

// Slow growth, Skoge et al.'s "slow" regime; gamma = 1e-2 is the slowest rate whose 1000-sphere
// run takes seconds (each e-fold of the pressure near jamming costs about 2 / gamma collisions per
// sphere).
const LsResult& slow_monodisperse() {
  static const LsResult r = generate_ls_packing(periodic_options(std::vector<double>(1000, 1.0), 1e-2, 1));
  return r;
}

}  // namespace

TEST(LsJamming, HardSphereFluidFollowsCarnahanStarling) {
  // No growth: the packer is plain event-driven MD of hard spheres at phi = 0.3, where
  // p = (1 + phi + phi^2 - phi^3) / (1 - phi)^3 = 3.974 (Carnahan & Starling, within 0.1 % of
  // simulations there). 100 collisions per sphere relax the RSA start; the next 300 give the
  // mean to about 0.3 % (window-to-window scatter); 1.5 % leaves room for N = 1000 finite-size
  // effects, which are O(1/N).
  LsOptions o = periodic_options(std::vector<double>(1000, 1.0), 0.0, 7);
  o.initial_packing_fraction = 0.3;
  LsPacker packer(o);
  int window = 0;
  double sum = 0.0;
  int counted = 0;
  packer.run([&](const LsProgress& g) {
    // Energy is conserved without growth: the thermostat has nothing to do.
    EXPECT_NEAR(g.temperature_before_rescale, 1.0, 1e-9);
    if (++window > 10) sum += g.reduced_pressure, ++counted;
    return window < 40;
  });
  const double phi = 0.3;
  const double carnahan_starling = (1 + phi + phi * phi - phi * phi * phi) / std::pow(1 - phi, 3);
  EXPECT_NEAR(packer.packing_fraction(), phi, 1e-14);
  EXPECT_NEAR(sum / counted, carnahan_starling, 0.015 * carnahan_starling);
  RecordProperty("mean_reduced_pressure", std::to_string(sum / counted));
}

TEST(LsJamming, SlowlyGrownEqualSpheresJamAtRandomClosePacking) {
  // Skoge et al. find phi_J ~ 0.64 for slow growth of N = 10^4..10^5 spheres (0.644 at their
  // slowest rates). At N = 1000 sample-to-sample scatter is about +-0.002 (Donev et al.
  // 2005 report the same size effect), so [0.63, 0.65] tests the physics, not the seed.
  const LsResult& r = slow_monodisperse();
  EXPECT_EQ(r.stop_reason, LsStopReason::jammed);
  EXPECT_GT(r.reduced_pressure, 1e12);
  EXPECT_GE(r.packing_fraction, 0.63);
  EXPECT_LE(r.packing_fraction, 0.65);
  EXPECT_NEAR(packing_fraction_of(r.bed), r.packing_fraction, 1e-12);
  EXPECT_GE(min_pair_gap_over_d(r.bed), -1e-9);
  // Jammed: near p = 1e12 contacts close to 1e-12 D, and what is left after removing rattlers is
  // held by about 6 contacts per sphere (isostatic, Skoge et al.). At this growth rate the
  // packing is a little short of it (the last decades of pressure come faster than the structure
  // relaxes), so the test asks for 5.5..6.2, and rattlers under 10 %.
  double rattlers = 0.0;
  const double z = backbone_contact_number(r.bed, 1e-9, rattlers);
  EXPECT_GT(z, 5.5);
  EXPECT_LT(z, 6.2);
  EXPECT_LT(rattlers, 0.10);
  RecordProperty("packing_fraction", std::to_string(r.packing_fraction));
  RecordProperty("backbone_contact_number", std::to_string(z));
  RecordProperty("rattler_fraction", std::to_string(rattlers));
}

TEST(LsJamming, FastGrowthJamsLower) {
  // Skoge et al.: the faster the growth, the earlier the spheres are caught in a
  // disordered cage. gamma = 0.3 lands near 0.61 for N = 1000, 0.03 below the slow run; the test
  // asks for 0.01, several times the scatter between seeds.
  const LsResult fast = generate_ls_packing(periodic_options(std::vector<double>(1000, 1.0), 0.3, 1));
  EXPECT_EQ(fast.stop_reason, LsStopReason::jammed);
  EXPECT_LT(fast.packing_fraction, slow_monodisperse().packing_fraction - 0.01);
  EXPECT_GT(fast.packing_fraction, 0.55);  // still a dense packing, not a blow-up
  RecordProperty("packing_fraction", std::to_string(fast.packing_fraction));
  EXPECT_GE(min_pair_gap_over_d(fast.bed), -1e-9);
}

TEST(LsJamming, PolydisperseSpheresJamDenser) {
  // Small spheres fill the gaps between large ones: uniform diameters in [0.7, 1.3] D jam near
  // 0.65 (the paper's DEM beds show the same trend, 0.624 -> 0.655 for w = 0 -> 0.5, Sec. 2.1).
  // The test asks for 0.004 above the equal spheres at the same rate, about twice their scatter.
  const LsResult poly = generate_ls_packing(periodic_options(uniform_diameters(1000, 0.3, 3), 1e-2, 1));
  EXPECT_EQ(poly.stop_reason, LsStopReason::jammed);
  EXPECT_GT(poly.packing_fraction, slow_monodisperse().packing_fraction + 0.004);
  EXPECT_LT(poly.packing_fraction, 0.68);
  RecordProperty("packing_fraction", std::to_string(poly.packing_fraction));
  EXPECT_GE(min_pair_gap_over_d(poly.bed), -1e-9);
  EXPECT_NEAR(packing_fraction_of(poly.bed), poly.packing_fraction, 1e-12);
}

TEST(LsJamming, WallsInZHoldEverySphereAndThePackingFractionIsTheBeds) {
  // The paper's geometry (Sec. 3.2), scaled down: periodic in x and y, walls in z.
  const std::vector<double> d(800, 1.0);
  LsOptions o;
  o.box = box_for_packing_fraction(d, {kD, 7.0, 0.64, true});
  const Vec3 origin{-0.01, 0.02, 0.5};  // an arbitrary one: walls at lo.z and hi.z
  o.box.lo += origin;
  o.box.hi += origin;
  o.relative_diameters = d;
  o.growth_rate = 0.05;
  o.seed = 4;
  LsPacker packer(o);
  int windows = 0;
  LsResult r;
  do {
    r = packer.run([](const LsProgress&) { return false; });  // stop at every window and look
    ++windows;
    const Bed bed = packer.bed();
    ASSERT_GE(min_wall_gap_over_d(bed), -1e-9) << "window " << windows;
    ASSERT_GE(min_pair_gap_over_d(bed), -1e-9) << "window " << windows;
  } while (r.stop_reason == LsStopReason::callback);
  EXPECT_EQ(r.stop_reason, LsStopReason::jammed);
  EXPECT_GT(windows, 10);
  EXPECT_NEAR(packing_fraction_of(r.bed), r.packing_fraction, 1e-12);
  // Flat walls order the spheres next to them and leave room at them: the bed is jammed but
  // looser than the periodic one at the same rate would be, and well above random loose packing.
  EXPECT_GT(r.packing_fraction, 0.58);
  EXPECT_LT(r.packing_fraction, 0.66);
  // Some spheres rest on each wall.
  int on_floor = 0, on_ceiling = 0;
  for (std::size_t i = 0; i < r.bed.size(); ++i) {
    on_floor += r.bed.position[i].z - r.bed.radius[i] - r.bed.box.lo.z < 1e-9 * kD;
    on_ceiling += r.bed.box.hi.z - r.bed.position[i].z - r.bed.radius[i] < 1e-9 * kD;
  }
  EXPECT_GT(on_floor, 10);
  EXPECT_GT(on_ceiling, 10);
  RecordProperty("packing_fraction", std::to_string(r.packing_fraction));
}

TEST(LsJamming, NoOverlapAndZeroMomentumAtEveryWindowInAPeriodicBox) {
  LsPacker packer(periodic_options(std::vector<double>(500, 1.0), 0.1, 2));
  Vec3 p0;
  for (const auto& v : packer.state().velocity) p0 += v;
  EXPECT_LT(norm(p0), 1e-12);
  LsResult r;
  int windows = 0;
  do {
    r = packer.run([](const LsProgress&) { return false; });
    ++windows;
    ASSERT_GE(min_pair_gap_over_d(packer.bed()), -1e-9) << "window " << windows;
    // Collisions exchange momentum pairwise and the thermostat scales all velocities alike, so
    // the total stays zero; rounding adds ~1e-16 per collision, and there are 5000 per window.
    Vec3 p;
    for (const auto& v : packer.state().velocity) p += v;
    ASSERT_LT(norm(p), 1e-9) << "window " << windows;
  } while (r.stop_reason == LsStopReason::callback);
  EXPECT_EQ(r.stop_reason, LsStopReason::jammed);
  EXPECT_GT(windows, 20);
}

TEST(LsJamming, StopsExactlyAtTheTargetPackingFraction) {
  LsOptions o = periodic_options(uniform_diameters(600, 0.2, 9), 0.05, 5);
  o.target_packing_fraction = 0.55;
  o.output_reference_diameter_m = kD;
  LsPacker packer(o);
  const LsResult r = packer.run();
  EXPECT_EQ(r.stop_reason, LsStopReason::target_packing_fraction);
  EXPECT_NEAR(r.packing_fraction, 0.55, 1e-14);
  EXPECT_NEAR(packing_fraction_of(r.bed), 0.55, 1e-12);
  // Rescaled so that D is what was asked, box included.
  EXPECT_NEAR(r.bed.reference_diameter_m, kD, 1e-15);
  for (std::size_t i = 0; i < r.bed.size(); ++i)
    EXPECT_NEAR(2.0 * r.bed.radius[i], o.relative_diameters[i] * kD, 1e-15);
  EXPECT_GE(min_pair_gap_over_d(r.bed), -1e-9);
  // Running on stops at once.
  const LsResult again = packer.run();
  EXPECT_EQ(again.stop_reason, LsStopReason::target_packing_fraction);
  EXPECT_EQ(again.events, r.events);
}

TEST(LsJamming, SameSeedSameBitsOtherSeedOtherBits) {
  LsOptions o = periodic_options(uniform_diameters(400, 0.1, 2), 0.1, 11);
  o.target_packing_fraction = 0.6;
  const LsResult a = generate_ls_packing(o);
  const LsResult b = generate_ls_packing(o);
  EXPECT_TRUE(same_bits(a.bed, b.bed));
  EXPECT_EQ(a.events, b.events);
  o.seed = 12;
  EXPECT_FALSE(same_bits(a.bed, generate_ls_packing(o).bed));
}

TEST(LsJamming, ResumingFromAStateGivesTheBitsOfARunThatNeverStopped) {
  LsOptions o = periodic_options(std::vector<double>(400, 1.0), 0.05, 21);
  const LsResult whole = generate_ls_packing(o);
  ASSERT_EQ(whole.stop_reason, LsStopReason::jammed);

  LsPacker first(o);
  int windows = 0;
  ASSERT_EQ(first.run([&](const LsProgress&) { return ++windows < 15; }).stop_reason, LsStopReason::callback);
  const LsState state = first.state();  // what a CLI would write to disk
  LsPacker second(o, state);
  const LsResult resumed = second.run();
  EXPECT_EQ(resumed.stop_reason, LsStopReason::jammed);
  EXPECT_TRUE(same_bits(whole.bed, resumed.bed));
  EXPECT_EQ(whole.events, resumed.events);
  EXPECT_EQ(whole.collisions, resumed.collisions);
  EXPECT_EQ(whole.reduced_pressure, resumed.reduced_pressure);
}
