// Size distributions and the lattice release: counts that sum to N and honour their quotas, equal
// volume per class, c_s recovered, normal and log-normal moments against the truncated laws'
// closed forms (exact counts to discretisation error, independent draws within sampling error),
// reproducible shuffles, and a released lattice checked by brute force for overlaps, periodic
// images included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "poresift/packing/lattice_release.hpp"
#include "poresift/bed/size_distribution.hpp"

using namespace poresift;
using namespace poresift::bed;
using namespace poresift::packing;

namespace {

constexpr double kD = 5e-3;  // the paper's D, m

SizeDistribution uniform_by_volume(double w) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::uniform;
  s.diameter_m = kD;
  s.half_width = w;
  return s;
}

SizeDistribution bidisperse(double w, double c_s) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::bidisperse;
  s.diameter_m = kD;
  s.half_width = w;
  s.small_fraction = c_s;
  return s;
}

SizeDistribution normal(FractionBasis basis, double sigma_over_D) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::normal;
  s.basis = basis;
  s.diameter_m = kD;
  s.sigma_m = sigma_over_D * kD;
  return s;
}

SizeDistribution log_normal(FractionBasis basis, double log_sigma) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::log_normal;
  s.basis = basis;
  s.diameter_m = kD;
  s.log_sigma = log_sigma;
  return s;
}

std::size_t total(const std::vector<ClassCount>& counts) {
  std::size_t n = 0;
  for (const auto& c : counts) n += c.count;
  return n;
}

double phi(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi); }
double Phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

struct MeanStd {
  double mean, std;
};

// A normal law N(mu, sigma) truncated to [a, b] (Johnson, Kotz & Balakrishnan, Continuous
// Univariate Distributions 1, Sec. 10.1).
MeanStd truncated_normal(double mu, double sigma, double a, double b) {
  const double al = (a - mu) / sigma, be = (b - mu) / sigma, Z = Phi(be) - Phi(al);
  const double shift = (phi(al) - phi(be)) / Z;
  const double var = sigma * sigma * (1.0 + (al * phi(al) - be * phi(be)) / Z - shift * shift);
  return {mu + sigma * shift, std::sqrt(var)};
}

// E[d^t] of a log-normal (median m, log-sd s) with ln d truncated to ln m ± k s: the truncated
// normal's moment generating function, E[e^{tX}] = e^{mu t + s² t²/2} [Phi(k − s t) − Phi(−k − s t)] / Z.
double truncated_log_normal_moment(double m, double s, double k, double t) {
  return std::pow(m, t) * std::exp(0.5 * s * s * t * t) * (Phi(k - s * t) - Phi(-k - s * t)) / (Phi(k) - Phi(-k));
}

MeanStd truncated_log_normal(double m, double s, double k) {
  const double m1 = truncated_log_normal_moment(m, s, k, 1.0), m2 = truncated_log_normal_moment(m, s, k, 2.0);
  return {m1, std::sqrt(m2 - m1 * m1)};
}

// The standard error of the sample volume-mean d43 = Σ d⁴ / Σ d³ of n independent draws, by the
// delta method for a ratio of means: Var ≈ E[(d⁴ − d43 d³)²] / (n E[d³]²), under the classes'
// number fractions.
double d43_standard_error(const std::vector<SizeClassFraction>& classes, std::size_t n) {
  double e3 = 0.0, e4 = 0.0;
  for (const auto& c : classes) {
    e3 += c.number_fraction * std::pow(c.diameter_m, 3);
    e4 += c.number_fraction * std::pow(c.diameter_m, 4);
  }
  const double d43 = e4 / e3;
  double v = 0.0;
  for (const auto& c : classes) {
    const double x = std::pow(c.diameter_m, 4) - d43 * std::pow(c.diameter_m, 3);
    v += c.number_fraction * x * x;
  }
  return std::sqrt(v / static_cast<double>(n)) / e3;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Counts

TEST(ClassCounts, SumToNAndHonourTheQuotaForManyNAndW) {
  std::vector<SizeDistribution> laws;
  for (double w : {0.0, 0.05, 0.1, 0.123, 0.2, 0.3, 0.33, 0.4, 0.5, 0.77}) {
    laws.push_back(uniform_by_volume(w));
    SizeDistribution by_number = uniform_by_volume(w);
    by_number.basis = FractionBasis::number;
    laws.push_back(by_number);
    laws.push_back(bidisperse(w, 0.3));
  }
  laws.push_back(normal(FractionBasis::volume, 0.1));
  laws.push_back(normal(FractionBasis::number, 0.25));
  laws.push_back(log_normal(FractionBasis::number, 0.3));
  for (const auto& law : laws) {
    const auto classes = size_classes(law);
    for (std::size_t n : {0u, 1u, 2u, 3u, 7u, 10u, 99u, 100u, 1000u, 14999u, 15000u, 15001u, 123457u}) {
      const auto counts = class_counts(law, n);
      ASSERT_EQ(counts.size(), classes.size());
      EXPECT_EQ(total(counts), n) << name(law.kind) << " w=" << law.half_width << " N=" << n;
      for (std::size_t i = 0; i < counts.size(); ++i) {
        const double quota = static_cast<double>(n) * classes[i].number_fraction;
        EXPECT_GE(static_cast<double>(counts[i].count), std::floor(quota) - 1e-9);
        EXPECT_LE(static_cast<double>(counts[i].count), std::ceil(quota) + 1e-9);
      }
    }
  }
}

TEST(ClassCounts, EveryClassHoldsTheSameVolumeWithinOneParticle) {
  for (double w : {0.1, 0.2, 0.3, 0.4, 0.5}) {
    for (std::size_t n : {1000u, 15000u, 100000u}) {
      const auto counts = class_counts(uniform_by_volume(w), n);
      // Equal volume per class: the common target is T = N / Σ d_j⁻³ (in units of d³, π/6 aside).
      double inverse_cubes = 0.0;
      for (const auto& c : counts) inverse_cubes += 1.0 / std::pow(c.diameter_m, 3);
      const double target = static_cast<double>(n) / inverse_cubes;
      for (const auto& c : counts) {
        const double d3 = std::pow(c.diameter_m, 3);
        EXPECT_LT(std::abs(static_cast<double>(c.count) * d3 - target), d3) << "w=" << w << " d=" << c.diameter_m;
      }
    }
  }
}

TEST(ClassCounts, BidisperseSmallVolumeFractionIsRecoveredWithinOneParticle) {
  for (double w : {0.2, 0.5}) {
    for (double c_s : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0}) {
      for (std::size_t n : {100u, 1001u, 15000u}) {
        const auto counts = class_counts(bidisperse(w, c_s), n);
        ASSERT_EQ(total(counts), n);
        double small = 0.0, all = 0.0, largest_particle = 0.0;
        for (const auto& c : counts) {
          const double v = std::pow(c.diameter_m, 3);
          all += static_cast<double>(c.count) * v;
          if (c.diameter_m < kD) small += static_cast<double>(c.count) * v;
          largest_particle = std::max(largest_particle, v);
        }
        EXPECT_LE(std::abs(small / all - c_s), largest_particle / all) << "w=" << w << " c_s=" << c_s << " N=" << n;
      }
    }
  }
}

TEST(ClassCounts, EndClassesDisappearWhenTheirFractionIsZero) {
  EXPECT_EQ(size_classes(bidisperse(0.2, 0.0)).size(), 1u);
  EXPECT_DOUBLE_EQ(size_classes(bidisperse(0.2, 1.0)).front().diameter_m, 0.8 * kD);
  EXPECT_EQ(size_classes(bidisperse(0.0, 0.4)).size(), 1u);  // w = 0: one size
}

// ---------------------------------------------------------------------------------------------
// Classes

TEST(SizeClasses, UniformKeepsBothEndsExactWhenTheRangeIsNotWholeIncrements) {
  const auto classes = size_classes(uniform_by_volume(0.123));  // 2w/0.01 = 24.6 -> 25 intervals
  ASSERT_EQ(classes.size(), 26u);
  EXPECT_DOUBLE_EQ(classes.front().diameter_m, 0.877 * kD);
  EXPECT_DOUBLE_EQ(classes.back().diameter_m, 1.123 * kD);
  const double step = classes[1].diameter_m - classes[0].diameter_m;
  for (std::size_t i = 1; i < classes.size(); ++i) EXPECT_NEAR(classes[i].diameter_m - classes[i - 1].diameter_m, step, 1e-15);
  for (const auto& c : classes) EXPECT_NEAR(c.volume_fraction, 1.0 / 26.0, 1e-15);
}

TEST(SizeClasses, VolumeAndNumberFractionsDifferByTheCube) {
  for (const auto& law : {uniform_by_volume(0.4), bidisperse(0.2, 0.25), normal(FractionBasis::volume, 0.15),
                          log_normal(FractionBasis::number, 0.2)}) {
    const auto classes = size_classes(law);
    double n_sum = 0.0, v_sum = 0.0, mean_d3 = 0.0;
    for (const auto& c : classes) {
      n_sum += c.number_fraction;
      v_sum += c.volume_fraction;
      mean_d3 += c.number_fraction * std::pow(c.diameter_m, 3);
    }
    EXPECT_NEAR(n_sum, 1.0, 1e-12);
    EXPECT_NEAR(v_sum, 1.0, 1e-12);
    for (const auto& c : classes)
      EXPECT_NEAR(c.volume_fraction, c.number_fraction * std::pow(c.diameter_m, 3) / mean_d3, 1e-12);
  }
}

TEST(SizeClasses, TableRowsAreSortedAndNormalisedByTheirBasis) {
  SizeDistribution s;
  s.kind = SizeDistributionKind::table;
  s.basis = FractionBasis::number;
  s.table = {{6e-3, 1.0}, {2e-3, 3.0}, {4e-3, 0.0}};
  const auto classes = size_classes(s);
  ASSERT_EQ(classes.size(), 2u);  // the zero row is dropped
  EXPECT_DOUBLE_EQ(classes[0].diameter_m, 2e-3);
  EXPECT_DOUBLE_EQ(classes[0].number_fraction, 0.75);
  // By volume: 3 × 8 against 1 × 216.
  EXPECT_NEAR(classes[0].volume_fraction, 24.0 / 240.0, 1e-15);
  EXPECT_DOUBLE_EQ(reference_diameter(s), 4e-3);
  s.basis = FractionBasis::volume;
  EXPECT_NEAR(size_classes(s)[0].volume_fraction, 0.75, 1e-15);
}

TEST(SizeClasses, ReferenceDiameterIsTheMidpointOfTheRange) {
  EXPECT_NEAR(reference_diameter(uniform_by_volume(0.5)), kD, 1e-18);
  EXPECT_NEAR(reference_diameter(bidisperse(0.2, 0.9)), kD, 1e-18);
  EXPECT_NEAR(reference_diameter(normal(FractionBasis::number, 0.1)), kD, 1e-18);
  // A log-normal's range is lopsided: its midpoint lies above the median D.
  const auto ln = size_classes(log_normal(FractionBasis::number, 0.3));
  EXPECT_GT(reference_diameter(log_normal(FractionBasis::number, 0.3)), kD * 1.05);
  EXPECT_NEAR(ln.front().diameter_m, kD * std::exp(-0.9), 0.5 * 0.01 * kD);
  EXPECT_NEAR(ln.back().diameter_m, kD * std::exp(0.9), 0.5 * 0.01 * kD);
}

TEST(SizeClasses, WideNormalIsTruncatedAtPositiveDiameters) {
  const auto classes = size_classes(normal(FractionBasis::number, 0.5));  // mean − 3 sigma < 0
  EXPECT_GT(classes.front().diameter_m, 0.0);
  EXPECT_NEAR(classes.back().diameter_m, 2.5 * kD, 1e-15);
}

TEST(Validate, RefusesWhatCannotBeADistribution) {
  auto refused = [](SizeDistribution s) { EXPECT_THROW(validate(s), std::invalid_argument); };
  SizeDistribution s = uniform_by_volume(1.0);
  refused(s);  // (1 − w) D = 0
  s = uniform_by_volume(-0.1);
  refused(s);
  s = uniform_by_volume(0.2);
  s.class_increment_over_D = 0.0;
  refused(s);
  s.class_increment_over_D = 1e-9;  // 4e8 classes
  EXPECT_THROW(size_classes(s), std::invalid_argument);
  s = bidisperse(0.2, 1.5);
  refused(s);
  s = normal(FractionBasis::number, 0.1);
  s.sigma_m = 0.0;
  refused(s);
  s = normal(FractionBasis::number, 0.1);
  s.diameter_m = std::nan("");
  refused(s);
  s = log_normal(FractionBasis::volume, -0.1);
  refused(s);
  s = log_normal(FractionBasis::volume, 0.1);
  s.truncation_sigmas = 0.0;
  refused(s);
  s = SizeDistribution{};
  s.kind = SizeDistributionKind::table;
  refused(s);  // no rows
  s.table = {{1e-3, 1.0}, {1e-3, 2.0}};
  refused(s);  // a diameter twice
  s.table = {{1e-3, 0.0}};
  refused(s);
  s.table = {{-1e-3, 1.0}};
  refused(s);
  s.table = {{1e-3, -1.0}, {2e-3, 2.0}};
  refused(s);
  EXPECT_NO_THROW(validate(uniform_by_volume(0.0)));
}

TEST(Names, RoundTrip) {
  for (auto k : {SizeDistributionKind::monodisperse, SizeDistributionKind::uniform, SizeDistributionKind::bidisperse,
                 SizeDistributionKind::normal, SizeDistributionKind::log_normal, SizeDistributionKind::table})
    EXPECT_EQ(parse_size_distribution_kind(name(k)), k);
  EXPECT_EQ(parse_fraction_basis("number"), FractionBasis::number);
  EXPECT_EQ(parse_fraction_basis(name(FractionBasis::volume)), FractionBasis::volume);
  EXPECT_FALSE(parse_size_distribution_kind("lognormal").has_value());
  EXPECT_FALSE(parse_fraction_basis("mass").has_value());
}

// ---------------------------------------------------------------------------------------------
// Moments

TEST(SizeMoments, ClassesAndTheirExpandedListAgree) {
  const auto counts = class_counts(uniform_by_volume(0.3), 5000);
  std::vector<double> list;
  for (const auto& c : counts) list.insert(list.end(), c.count, c.diameter_m);
  const auto a = size_moments(class_fractions(counts));
  const auto b = size_moments(list);
  EXPECT_EQ(b.particles, 5000u);
  EXPECT_NEAR(a.mean_by_number_m, b.mean_by_number_m, 1e-15);
  EXPECT_NEAR(a.std_by_number_m, b.std_by_number_m, 1e-15);
  EXPECT_NEAR(a.mean_by_volume_m, b.mean_by_volume_m, 1e-15);
  EXPECT_NEAR(a.std_by_volume_m, b.std_by_volume_m, 1e-15);
  EXPECT_NEAR(a.sauter_mean_m, b.sauter_mean_m, 1e-15);
  EXPECT_DOUBLE_EQ(a.min_diameter_m, 0.7 * kD);
  EXPECT_DOUBLE_EQ(b.max_diameter_m, 1.3 * kD);
}

TEST(SizeMoments, BidisperseMeansHaveTheirClosedForms) {
  // Two sizes a, b with number fractions p, 1 − p.
  std::vector<double> list = {1.0, 1.0, 1.0, 2.0};
  const auto m = size_moments(list);
  EXPECT_DOUBLE_EQ(m.mean_by_number_m, 1.25);
  EXPECT_NEAR(m.std_by_number_m, std::sqrt(0.1875), 1e-15);
  EXPECT_DOUBLE_EQ(m.sauter_mean_m, (3.0 + 8.0) / (3.0 + 4.0));
  EXPECT_DOUBLE_EQ(m.mean_by_volume_m, (3.0 + 16.0) / (3.0 + 8.0));
  EXPECT_THROW(size_moments(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(size_moments(std::vector<double>{1.0, 0.0}), std::invalid_argument);
}

// Exact counts reproduce the truncated laws up to the binning (each class stands for a bin of width
// h = 0.01 D: the variance moves by about h²/12, Sheppard's correction, i.e. the sd by h²/(24 sigma)).
TEST(SizeMoments, NormalAndLogNormalClassesMatchTheTruncatedLaws) {
  const double h = 0.01 * kD;
  for (double s_over_D : {0.05, 0.1, 0.2}) {
    const double sigma = s_over_D * kD;
    const MeanStd law = truncated_normal(kD, sigma, kD - 3 * sigma, kD + 3 * sigma);
    const auto by_number = size_moments(size_classes(normal(FractionBasis::number, s_over_D)));
    EXPECT_NEAR(by_number.mean_by_number_m, law.mean, 1e-12 * kD);
    EXPECT_NEAR(by_number.std_by_number_m, law.std, h * h / (12.0 * sigma)) << s_over_D;
    const auto by_volume = size_moments(size_classes(normal(FractionBasis::volume, s_over_D)));
    EXPECT_NEAR(by_volume.mean_by_volume_m, law.mean, 1e-12 * kD);
    EXPECT_NEAR(by_volume.std_by_volume_m, law.std, h * h / (12.0 * sigma)) << s_over_D;
  }
  for (double s : {0.1, 0.25, 0.4}) {
    const MeanStd law = truncated_log_normal(kD, s, 3.0);
    const double sd = law.std;
    // Asymmetric bins also shift the mean, by O(h² f'/f): bounded here by h²/sigma_d.
    const auto by_number = size_moments(size_classes(log_normal(FractionBasis::number, s)));
    EXPECT_NEAR(by_number.mean_by_number_m, law.mean, h * h / sd) << s;
    EXPECT_NEAR(by_number.std_by_number_m, sd, h * h / (12.0 * sd) + h * h / sd) << s;
    const auto by_volume = size_moments(size_classes(log_normal(FractionBasis::volume, s)));
    EXPECT_NEAR(by_volume.mean_by_volume_m, law.mean, h * h / sd) << s;
    EXPECT_NEAR(by_volume.std_by_volume_m, sd, h * h / (12.0 * sd) + h * h / sd) << s;
    // The number-weighted d43 of a log-normal is E[d⁴]/E[d³].
    EXPECT_NEAR(by_number.mean_by_volume_m,
                truncated_log_normal_moment(kD, s, 3.0, 4.0) / truncated_log_normal_moment(kD, s, 3.0, 3.0),
                2.0 * h * h / sd)
        << s;
  }
}

// 1e5 independent draws recover the laws within 5 standard errors (plus the binning above); the
// chance of a false failure per check is below 1e-6.
TEST(SizeMoments, IndependentDrawsRecoverNormalAndLogNormalMoments) {
  constexpr std::size_t n = 100000;
  const double h = 0.01 * kD, root_n = std::sqrt(static_cast<double>(n));
  std::mt19937_64 rng(20240611);
  {
    const double sigma = 0.1 * kD;
    const MeanStd law = truncated_normal(kD, sigma, kD - 3 * sigma, kD + 3 * sigma);
    const auto d = draw_diameters(normal(FractionBasis::number, 0.1), n, rng, SizeDrawing::independent);
    ASSERT_EQ(d.diameter_m.size(), n);
    const auto m = size_moments(d.diameter_m);
    EXPECT_NEAR(m.mean_by_number_m, law.mean, 5.0 * law.std / root_n);
    // SE of a sample sd is at most sigma / sqrt(2n) for a law with kurtosis <= 3 (a truncated normal).
    EXPECT_NEAR(m.std_by_number_m, law.std, 5.0 * law.std / std::sqrt(2.0 * n) + h * h / (12.0 * sigma));
  }
  {
    const auto law = size_moments(size_classes(normal(FractionBasis::volume, 0.15)));
    const auto classes = size_classes(normal(FractionBasis::volume, 0.15));
    const auto d = draw_diameters(normal(FractionBasis::volume, 0.15), n, rng, SizeDrawing::independent);
    const auto m = size_moments(d.diameter_m);
    EXPECT_NEAR(m.mean_by_volume_m, law.mean_by_volume_m, 5.0 * d43_standard_error(classes, n));
    EXPECT_NEAR(m.mean_by_number_m, law.mean_by_number_m, 5.0 * law.std_by_number_m / root_n);
  }
  {
    const MeanStd law = truncated_log_normal(kD, 0.25, 3.0);
    const auto d = draw_diameters(log_normal(FractionBasis::number, 0.25), n, rng, SizeDrawing::independent);
    const auto m = size_moments(d.diameter_m);
    EXPECT_NEAR(m.mean_by_number_m, law.mean, 5.0 * law.std / root_n + h * h / law.std);
    // Log-normal kurtosis exceeds 3; use the truncated law's own fourth central moment.
    const double s = 0.25, k = 3.0;
    double mu4 = 0.0;
    {
      const double e1 = law.mean;
      const double e[5] = {1.0, e1, truncated_log_normal_moment(kD, s, k, 2.0), truncated_log_normal_moment(kD, s, k, 3.0),
                           truncated_log_normal_moment(kD, s, k, 4.0)};
      mu4 = e[4] - 4 * e1 * e[3] + 6 * e1 * e1 * e[2] - 3 * std::pow(e1, 4);
    }
    const double se_sd = std::sqrt((mu4 - std::pow(law.std, 4)) / static_cast<double>(n)) / (2.0 * law.std);
    EXPECT_NEAR(m.std_by_number_m, law.std, 5.0 * se_sd + 2.0 * h * h / law.std);
  }
  {
    const auto classes = size_classes(log_normal(FractionBasis::volume, 0.3));
    const auto law = size_moments(classes);
    const auto d = draw_diameters(log_normal(FractionBasis::volume, 0.3), n, rng, SizeDrawing::independent);
    EXPECT_NEAR(size_moments(d.diameter_m).mean_by_volume_m, law.mean_by_volume_m, 5.0 * d43_standard_error(classes, n));
  }
}

// ---------------------------------------------------------------------------------------------
// Drawing and its randomness

TEST(DrawDiameters, ExactCountsAreTheClassCountsShuffled) {
  const SizeDistribution law = uniform_by_volume(0.5);
  std::mt19937_64 rng(7);
  const auto d = draw_diameters(law, 15000, rng);
  ASSERT_EQ(d.diameter_m.size(), 15000u);
  EXPECT_NEAR(d.reference_diameter_m, kD, 1e-18);
  std::map<double, std::size_t> seen;
  for (double x : d.diameter_m) ++seen[x];
  for (const auto& c : class_counts(law, 15000)) EXPECT_EQ(seen[c.diameter_m], c.count) << c.diameter_m;
  // Shuffled: the first thousand are not sorted, and both ends of the range occur among them.
  EXPECT_FALSE(std::is_sorted(d.diameter_m.begin(), d.diameter_m.begin() + 1000));
  const auto [lo, hi] = std::minmax_element(d.diameter_m.begin(), d.diameter_m.begin() + 1000);
  EXPECT_LT(*lo, 0.6 * kD);
  EXPECT_GT(*hi, 1.4 * kD);
}

TEST(DrawDiameters, SameSeedSameBedOtherSeedOtherOrder) {
  for (auto drawing : {SizeDrawing::exact_counts, SizeDrawing::independent}) {
    std::mt19937_64 a(42), b(42), c(43);
    const auto x = draw_diameters(uniform_by_volume(0.3), 2000, a, drawing);
    const auto y = draw_diameters(uniform_by_volume(0.3), 2000, b, drawing);
    const auto z = draw_diameters(uniform_by_volume(0.3), 2000, c, drawing);
    EXPECT_EQ(x.diameter_m, y.diameter_m);
    EXPECT_NE(x.diameter_m, z.diameter_m);
  }
}

TEST(PortableRandomness, UsesOnlyTheEnginesStandardisedOutput) {
  // The standard fixes mt19937_64's 10000th output from the default seed ([rand.predef]); every
  // helper is built on that output, so these values hold with any standard library.
  std::mt19937_64 engine;
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ull);
  std::mt19937_64 a(5), b(5);
  const std::uint64_t raw = b();
  EXPECT_EQ(uniform_01(a), static_cast<double>(raw >> 11) * 0x1.0p-53);
  // A recorded permutation: fails if the shuffle ever changes (std::shuffle would differ by library).
  std::vector<double> v = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::mt19937_64 r(2024);
  portable_shuffle(v, r);
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  std::mt19937_64 r2(2024);
  std::vector<double> w = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  for (std::size_t i = w.size(); i > 1; --i) {
    // Fisher–Yates by hand, with the unbiased bound of uniform_below.
    const std::uint64_t bound = i, threshold = (0 - bound) % bound;
    std::uint64_t x;
    do x = r2();
    while (x < threshold);
    std::swap(w[i - 1], w[x % bound]);
  }
  EXPECT_EQ(v, w);
}

TEST(PortableRandomness, UniformBelowIsInRangeAndUnbiased) {
  std::mt19937_64 rng(1);
  constexpr std::size_t draws = 60000;
  std::vector<std::size_t> hits(3, 0);
  for (std::size_t i = 0; i < draws; ++i) {
    const auto k = uniform_below(rng, 3);
    ASSERT_LT(k, 3u);
    ++hits[k];
  }
  const double expected = draws / 3.0, sd = std::sqrt(draws * (1.0 / 3.0) * (2.0 / 3.0));
  for (auto h : hits) EXPECT_NEAR(static_cast<double>(h), expected, 5.0 * sd);
  EXPECT_EQ(uniform_below(rng, 1), 0u);
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform_01(rng);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Lattice release

namespace {

// Brute force over every pair and every periodic image shift (−1, 0, 1)² (a sphere against its own
// images too), rather than a minimum image, which would miss an image pair in a box only one or
// two sites wide: the smallest gap |c_i − c_j − shift| − r_i − r_j found, m.
double smallest_gap(const Bed& bed) {
  const double lx = bed.box.length(0), ly = bed.box.length(1);
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bed.size(); ++i)
    for (std::size_t j = i; j < bed.size(); ++j)
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          if (i == j && sx == 0 && sy == 0) continue;
          const Vec3 d = bed.position[i] - bed.position[j] - Vec3{sx * lx, sy * ly, 0.0};
          gap = std::min(gap, norm(d) - bed.radius[i] - bed.radius[j]);
        }
  return gap;
}

}  // namespace

TEST(LatticeRelease, NoOverlapsIncludingPeriodicImagesForAnyJitter) {
  std::mt19937_64 rng(11);
  const auto diameters = draw_diameters(uniform_by_volume(0.5), 600, rng).diameter_m;
  // Pitch 7.875 mm: 12, 2, 2 and 1 sites per row (3.2 D: spacing 8 mm, barely above the pitch).
  for (double side_over_D : {20.0, 4.0, 3.2, 1.6}) {
    for (double jitter : {0.0, 0.5, 1.0}) {
      LatticeRelease o;
      o.side_x_m = side_over_D * kD;
      o.side_y_m = 0.9 * side_over_D * kD + 1e-3;  // a different side in y
      o.jitter = jitter;
      const auto out = release_on_lattice(diameters, o, rng);
      const double gap = smallest_gap(out.bed);
      // jitter = 1 may let spheres touch (gap 0 up to rounding), never overlap.
      if (jitter < 1.0) EXPECT_GT(gap, 0.0) << side_over_D << " " << jitter;
      else EXPECT_GT(gap, -1e-15) << side_over_D;
    }
  }
}

TEST(LatticeRelease, SpheresLieInTheBoxAboveTheFloorOnAnEvenPeriodicLattice) {
  std::mt19937_64 rng(3);
  const auto diameters = draw_diameters(uniform_by_volume(0.2), 15000, rng).diameter_m;
  LatticeRelease o;
  o.side_x_m = o.side_y_m = 20.0 * kD;
  o.origin_x_m = -0.05;
  o.origin_y_m = 0.02;
  o.floor_z_m = 0.1;
  o.jitter = 0.8;
  o.reference_diameter_m = kD;
  const auto out = release_on_lattice(diameters, o, rng);
  const Bed& bed = out.bed;
  ASSERT_EQ(bed.size(), 15000u);
  EXPECT_DOUBLE_EQ(out.pitch_m, 1.2 * kD * 1.05);
  EXPECT_EQ(out.sites_x, static_cast<std::size_t>(std::floor(20.0 / (1.2 * 1.05))));  // 15
  EXPECT_EQ(out.sites_y, out.sites_x);
  EXPECT_GE(out.spacing_x_m, out.pitch_m);
  EXPECT_NEAR(out.spacing_x_m * static_cast<double>(out.sites_x), o.side_x_m, 1e-15);
  EXPECT_EQ(out.layers, (15000 + 224) / 225);
  EXPECT_TRUE(bed.box.periodic[0] && bed.box.periodic[1] && !bed.box.periodic[2]);
  EXPECT_DOUBLE_EQ(bed.reference_diameter(), kD);
  EXPECT_TRUE(bed.velocity.empty());
  double top = -1.0;
  for (std::size_t i = 0; i < bed.size(); ++i) {
    const Vec3& c = bed.position[i];
    const double r = bed.radius[i];
    EXPECT_DOUBLE_EQ(2.0 * r, diameters[i]);  // list order kept
    EXPECT_EQ(bed.id[i], static_cast<std::int64_t>(i));
    EXPECT_GE(c.x - r, bed.box.lo.x);
    EXPECT_LT(c.x + r, bed.box.hi.x);
    EXPECT_GE(c.y - r, bed.box.lo.y);
    EXPECT_LT(c.y + r, bed.box.hi.y);
    EXPECT_GE(c.z - r, o.floor_z_m);
    top = std::max(top, c.z + r);
  }
  EXPECT_DOUBLE_EQ(out.top_m, top);
  EXPECT_DOUBLE_EQ(bed.box.hi.z, top);
}

TEST(LatticeRelease, JitterAndVelocitiesAreSeededAndIndependent) {
  std::mt19937_64 sizes(5);
  const auto diameters = draw_diameters(bidisperse(0.2, 0.5), 500, sizes).diameter_m;
  LatticeRelease o;
  o.side_x_m = o.side_y_m = 10.0 * kD;
  o.jitter = 0.3;
  std::mt19937_64 a(9), b(9);
  const auto still = release_on_lattice(diameters, o, a);
  o.speed_m_s = 0.01;
  const auto moving = release_on_lattice(diameters, o, b);
  EXPECT_EQ(still.bed.position, moving.bed.position);  // velocities are drawn after every position
  ASSERT_EQ(moving.bed.velocity.size(), 500u);
  double largest = 0.0;
  for (const auto& v : moving.bed.velocity) largest = std::max({largest, std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  EXPECT_LE(largest, 0.01);
  EXPECT_GT(largest, 0.009);
  std::mt19937_64 c(10);
  EXPECT_NE(release_on_lattice(diameters, o, c).bed.position, still.bed.position);
  // Jitter moves spheres only horizontally: layers stay flat.
  for (std::size_t i = 0; i < still.bed.size(); ++i) {
    const double layer = std::floor(static_cast<double>(i) / static_cast<double>(still.sites_x * still.sites_y));
    EXPECT_NEAR(still.bed.position[i].z, (layer + 0.5) * still.pitch_m, 1e-15);
  }
}

TEST(LatticeRelease, TypesRankTheDistinctDiameters) {
  LatticeRelease o;
  o.side_x_m = o.side_y_m = 0.05;
  std::mt19937_64 rng(1);
  const std::vector<double> d = {6e-3, 4e-3, 4e-3, 6e-3, 5e-3};
  const auto out = release_on_lattice(d, o, rng);
  EXPECT_EQ(out.bed.type, (std::vector<std::int32_t>{3, 1, 1, 3, 2}));
}

TEST(LatticeRelease, RefusesWhatCannotBePlaced) {
  std::mt19937_64 rng(1);
  const std::vector<double> d = {5e-3, 5e-3};
  LatticeRelease o;
  o.side_x_m = o.side_y_m = 0.05;
  EXPECT_THROW(release_on_lattice(std::vector<double>{}, o, rng), std::invalid_argument);
  EXPECT_THROW(release_on_lattice(std::vector<double>{5e-3, -1e-3}, o, rng), std::invalid_argument);
  auto bad = o;
  bad.side_x_m = 5e-3;  // shorter than one pitch, 5.25 mm
  EXPECT_THROW(release_on_lattice(d, bad, rng), std::invalid_argument);
  bad = o;
  bad.jitter = 1.5;
  EXPECT_THROW(release_on_lattice(d, bad, rng), std::invalid_argument);
  bad = o;
  bad.gap = -0.1;
  EXPECT_THROW(release_on_lattice(d, bad, rng), std::invalid_argument);
  bad = o;
  bad.speed_m_s = -1.0;
  EXPECT_THROW(release_on_lattice(d, bad, rng), std::invalid_argument);
  bad = o;
  bad.side_y_m = std::nan("");
  EXPECT_THROW(release_on_lattice(d, bad, rng), std::invalid_argument);
}
