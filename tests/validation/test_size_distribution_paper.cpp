// The paper's bed size distributions (Vyas et al., Sec. 2.1, "Simulation methodology"):
//   "there are 21 distinct diameters ranging from 4.5 mm to 5.5 mm for w = 0.1, and 101 distinct
//    diameters ranging from 2.5 mm to 7.5 mm for w = 0.5" (increment 0.05 mm, D = 5 mm);
//   "The total volume ... of particles for each diameter increment is identical";
//   "only 0.87% of bed particles have a diameter of 7.5 mm but 19.89% have a diameter of 2.5 mm.
//    All other cases (with smaller w) have a larger number of largest particles and a smaller
//    number of smallest particles";
//   "Exactly 15000 bed particles fill the box [20D x 20D] ... bed height ranging from about 25D to
//    30D"; packing fraction 0.624 (w = 0) to 0.655 (w = 0.5); bidisperse w = 0.2 with
//    c_s = 0.1, 0.25, 0.5, 0.75, 0.9.
//
// What the arithmetic gives, and where it parts from the printed numbers:
// - Per class (0.05 mm), equal volume makes the 2.5 mm class 4.40 % of 15,000 particles (660) and
//   the 7.5 mm class 0.16 % (24): no rounding of any kind turns these into 19.89 % and 0.87 %,
//   whose ratio (22.9) is not even the (7.5/2.5)³ = 27 of two single classes.
// - The printed pair matches, instead (our reading), the end twentieths of the range (0.25 mm bins,
//   i.e. a 20-bin histogram): 19.63 % and 0.847 % exactly, and within binomial noise of a bed of
//   15,000 randomly drawn particles (sigma 0.32 % and 0.075 %). That reading also makes the
//   "all other cases" sentence true, which per class it is not (w = 0.1 has 958 particles of its
//   smallest size, more than w = 0.5's 660).
// - 15,000 particles of the stated distribution at the stated packing fractions stand 31.5D tall
//   at w = 0 and 16.6D at w = 0.5: the "about 25D to 30D" holds for w <= 0.3 only.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "poresift/bed/contacts.hpp"
#include "poresift/packing/lattice_release.hpp"
#include "poresift/bed/size_distribution.hpp"

using namespace poresift;
using namespace poresift::bed;
using namespace poresift::packing;

namespace {

constexpr double kD = 5e-3;           // m
constexpr double kIncrement = 0.05e-3;  // m
constexpr std::size_t kParticles = 15000;

SizeDistribution paper_polydisperse(double w) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::uniform;
  s.basis = FractionBasis::volume;
  s.diameter_m = kD;
  s.half_width = w;
  s.class_increment_over_D = kIncrement / kD;
  return s;
}

SizeDistribution paper_bidisperse(double c_s) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::bidisperse;
  s.basis = FractionBasis::volume;
  s.diameter_m = kD;
  s.half_width = 0.2;
  s.small_fraction = c_s;
  return s;
}

double percent(std::size_t count) { return 100.0 * static_cast<double>(count) / static_cast<double>(kParticles); }

// One standard deviation of a class share p (in %) among kParticles independent draws.
double binomial_sigma_percent(double p_percent) {
  const double p = p_percent / 100.0;
  return 100.0 * std::sqrt(p * (1.0 - p) / static_cast<double>(kParticles));
}

// The first or last twentieth of [(1 − w)D, (1 + w)D]: the classes whose diameter lies within
// 2wD/20 of that end (end class included, the class on the bin edge not: (n − 1)/20 classes).
std::size_t end_twentieth(const std::vector<ClassCount>& counts, bool smallest) {
  const std::size_t k = (counts.size() - 1) / 20;
  std::size_t n = 0;
  for (std::size_t i = 0; i < k; ++i) n += counts[smallest ? i : counts.size() - 1 - i].count;
  return n;
}

}  // namespace

TEST(PaperSizeClasses, DiscreteDiametersInStepsOfFiftyMicrons) {
  const struct {
    double w;
    std::size_t classes;
  } cases[] = {{0.1, 21}, {0.2, 41}, {0.3, 61}, {0.4, 81}, {0.5, 101}};
  for (const auto& c : cases) {
    const auto classes = size_classes(paper_polydisperse(c.w));
    ASSERT_EQ(classes.size(), c.classes) << "w=" << c.w;
    for (std::size_t i = 0; i < classes.size(); ++i)
      EXPECT_NEAR(classes[i].diameter_m, (1.0 - c.w) * kD + static_cast<double>(i) * kIncrement, 1e-15) << c.w << " " << i;
    EXPECT_NEAR(reference_diameter(paper_polydisperse(c.w)), kD, 1e-18);
  }
  EXPECT_DOUBLE_EQ(size_classes(paper_polydisperse(0.1)).front().diameter_m, 4.5e-3);
  EXPECT_DOUBLE_EQ(size_classes(paper_polydisperse(0.5)).back().diameter_m, 7.5e-3);
  EXPECT_EQ(size_classes(paper_polydisperse(0.0)).size(), 1u);  // w = 0: the monodisperse bed
}

TEST(PaperSizeClasses, EqualVolumePerIncrementSoNumbersFallAsInverseCube) {
  for (double w : {0.1, 0.3, 0.5}) {
    const auto classes = size_classes(paper_polydisperse(w));
    for (const auto& c : classes) {
      EXPECT_NEAR(c.volume_fraction, 1.0 / static_cast<double>(classes.size()), 1e-15);
      EXPECT_NEAR(c.number_fraction / classes.front().number_fraction,
                  std::pow(classes.front().diameter_m / c.diameter_m, 3), 1e-12);
    }
  }
}

// Exact counts for 15,000 particles (largest remainder). Per class, the 2.5 mm and 7.5 mm shares
// at w = 0.5 are 4.40 % and 0.16 %, against the paper's 19.89 % and 0.87 % (see the file comment).
TEST(PaperCounts, FifteenThousandParticlesPerClass) {
  const struct {
    double w;
    std::size_t smallest, largest;
  } cases[] = {{0.1, 958, 525}, {0.2, 656, 194}, {0.3, 590, 92}, {0.4, 599, 47}, {0.5, 660, 24}};
  for (const auto& c : cases) {
    const auto counts = class_counts(paper_polydisperse(c.w), kParticles);
    std::size_t sum = 0;
    for (const auto& k : counts) sum += k.count;
    EXPECT_EQ(sum, kParticles);
    EXPECT_EQ(counts.front().count, c.smallest) << "w=" << c.w;
    EXPECT_EQ(counts.back().count, c.largest) << "w=" << c.w;
  }
  const auto w05 = class_counts(paper_polydisperse(0.5), kParticles);
  EXPECT_NEAR(percent(w05.front().count), 4.40, 0.005);
  EXPECT_NEAR(percent(w05.back().count), 0.16, 0.005);
  // The printed shares are no single class's: each is many binomial sigmas from it.
  EXPECT_GT(std::abs(19.89 - percent(w05.front().count)), 20.0 * binomial_sigma_percent(19.89));
  EXPECT_GT(std::abs(0.87 - percent(w05.back().count)), 5.0 * binomial_sigma_percent(0.87));
}

TEST(PaperCounts, PrintedSharesAreTheEndTwentiethsOfTheRange) {
  const auto counts = class_counts(paper_polydisperse(0.5), kParticles);
  const double small = percent(end_twentieth(counts, true)), large = percent(end_twentieth(counts, false));
  EXPECT_EQ(end_twentieth(counts, true), 2945u);  // 2.50-2.70 mm
  EXPECT_EQ(end_twentieth(counts, false), 127u);  // 7.30-7.50 mm
  EXPECT_NEAR(small, 19.63, 0.005);
  EXPECT_NEAR(large, 0.847, 0.0005);
  // A bed drawn at random from this law would print these within two sigma.
  EXPECT_NEAR(19.89, small, 2.0 * binomial_sigma_percent(small));
  EXPECT_NEAR(0.87, large, 2.0 * binomial_sigma_percent(large));
}

TEST(PaperCounts, NarrowerBedsHaveMoreOfTheirLargestAndFewerOfTheirSmallest) {
  std::size_t previous_small = 0, previous_large = kParticles;
  std::vector<std::size_t> smallest_class;
  for (double w : {0.1, 0.2, 0.3, 0.4, 0.5}) {
    const auto counts = class_counts(paper_polydisperse(w), kParticles);
    // End twentieths: strictly monotone in w, as the paper says.
    EXPECT_GT(end_twentieth(counts, true), previous_small) << w;
    EXPECT_LT(end_twentieth(counts, false), previous_large) << w;
    previous_small = end_twentieth(counts, true);
    previous_large = end_twentieth(counts, false);
    smallest_class.push_back(counts.front().count);
  }
  // Per class the sentence fails for the smallest size: w = 0.1 has more of it than w = 0.5.
  EXPECT_GT(smallest_class.front(), smallest_class.back());
}

TEST(PaperCounts, BidisperseConcentrations) {
  const struct {
    double c_s;
    std::size_t small, large;
  } cases[] = {{0.1, 4091, 10909}, {0.25, 7941, 7059}, {0.5, 11571, 3429}, {0.75, 13652, 1348}, {0.9, 14522, 478}};
  for (const auto& c : cases) {
    const auto counts = class_counts(paper_bidisperse(c.c_s), kParticles);
    ASSERT_EQ(counts.size(), 2u);
    EXPECT_DOUBLE_EQ(counts[0].diameter_m, 4e-3);
    EXPECT_DOUBLE_EQ(counts[1].diameter_m, 6e-3);
    EXPECT_EQ(counts[0].count, c.small) << c.c_s;
    EXPECT_EQ(counts[1].count, c.large) << c.c_s;
    EXPECT_NEAR(class_fractions(counts)[0].volume_fraction, c.c_s, 6e-5) << c.c_s;
  }
}

// Solid volume over (20D)² and the packing fraction: the settled height these counts imply.
TEST(PaperArithmetic, BedHeightsImpliedByTheCountsAndPackingFractions) {
  const auto height_over_D = [](double w, double packing) {
    double solid = 0.0;
    for (const auto& c : class_counts(paper_polydisperse(w), kParticles))
      solid += static_cast<double>(c.count) * std::numbers::pi / 6.0 * std::pow(c.diameter_m, 3);
    return solid / (400.0 * kD * kD * packing) / kD;
  };
  EXPECT_NEAR(height_over_D(0.0, 0.624), 31.47, 0.01);
  EXPECT_NEAR(height_over_D(0.3, 0.655), 24.66, 0.01);
  EXPECT_NEAR(height_over_D(0.5, 0.655), 16.64, 0.01);
}

// The paper's release: 15,000 particles (w = 0.5) on a lattice in a 20D x 20D periodic box.
TEST(PaperRelease, FifteenThousandParticlesStartWithoutContacts) {
  std::mt19937_64 rng(2025);
  const auto sizes = draw_diameters(paper_polydisperse(0.5), kParticles, rng);
  LatticeRelease o;
  o.side_x_m = o.side_y_m = 20.0 * kD;
  o.jitter = 0.5;
  o.reference_diameter_m = sizes.reference_diameter_m;
  const auto out = release_on_lattice(sizes.diameter_m, o, rng);
  EXPECT_EQ(out.sites_x, 12u);  // 100 mm / 7.875 mm
  EXPECT_EQ(out.layers, 105u);
  EXPECT_TRUE(find_contacts(out.bed, 0.0).empty());
  EXPECT_DOUBLE_EQ(out.bed.reference_diameter(), kD);
}
