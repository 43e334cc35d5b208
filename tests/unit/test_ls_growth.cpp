// The kernels of the Lubachevsky–Stillinger packer (include/poresift/packing/ls_growth.hpp): when
// two growing spheres meet, when a growing sphere meets a wall or leaves its neighbourhood, and
// what a collision does to the velocities. Closed-form cases, each solvable by hand, plus the
// invariants of the collision rule (momentum, the normal and tangential parts, energy without
// growth) over random pairs. The option checks and the box helper are here too: they need no run.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "poresift/packing/ls_growth.hpp"

using namespace poresift;
using namespace poresift::bed;
using namespace poresift::packing;

namespace {

GrowingPair pair(Vec3 r, Vec3 v, double sigma, double sigma_rate) { return {r, v, sigma, sigma_rate}; }

}  // namespace

TEST(LsPairCollisionTime, HeadOnWithoutGrowth) {
  // Gap 2 closing at speed 1.
  EXPECT_DOUBLE_EQ(pair_collision_time(pair({3, 0, 0}, {-1, 0, 0}, 1.0, 0.0)), 2.0);
}

TEST(LsPairCollisionTime, AtRestGrowing) {
  // 3 = 1 + 0.5 t.
  EXPECT_DOUBLE_EQ(pair_collision_time(pair({3, 0, 0}, {0, 0, 0}, 1.0, 0.5)), 4.0);
}

TEST(LsPairCollisionTime, ApproachingAndGrowing) {
  // 3 - t = 1 + t.
  EXPECT_DOUBLE_EQ(pair_collision_time(pair({3, 0, 0}, {-1, 0, 0}, 1.0, 1.0)), 1.0);
}

TEST(LsPairCollisionTime, OffCentreHitAndMiss) {
  // Impact parameter 0.6 < sigma = 1: contact when the x gap is sqrt(1 - 0.36) = 0.8.
  EXPECT_NEAR(pair_collision_time(pair({5, 0.6, 0}, {-1, 0, 0}, 1.0, 0.0)), 4.2, 1e-14);
  // Impact parameter 2 > 1: they pass.
  EXPECT_EQ(pair_collision_time(pair({5, 2, 0}, {-1, 0, 0}, 1.0, 0.0)), kNoCollision);
  // ... unless they grow: 2 = 1 + sigma' t at the closest approach t = 5 when sigma' = 0.2, and
  // the contact comes earlier, where |(5 - t, 2)| = 1 + 0.2 t: 0.96 t^2 - 10.4 t + 28 = 0.
  const double t = pair_collision_time(pair({5, 2, 0}, {-1, 0, 0}, 1.0, 0.2));
  EXPECT_NEAR(t, (10.4 - std::sqrt(10.4 * 10.4 - 4 * 0.96 * 28)) / (2 * 0.96), 1e-12);
}

TEST(LsPairCollisionTime, SeparatingPairsMeetOnlyIfGrowthOutrunsThem) {
  EXPECT_EQ(pair_collision_time(pair({2, 0, 0}, {0.5, 0, 0}, 1.0, 0.0)), kNoCollision);
  EXPECT_EQ(pair_collision_time(pair({2, 0, 0}, {1.5, 0, 0}, 1.0, 1.0)), kNoCollision);
  // 2 + 0.5 t = 1 + t.
  EXPECT_DOUBLE_EQ(pair_collision_time(pair({2, 0, 0}, {0.5, 0, 0}, 1.0, 1.0)), 2.0);
}

TEST(LsPairCollisionTime, TouchingPairs) {
  // Touching and closing: now. Touching and opening: never again, even growing (the gap can only
  // open faster than sigma grows when the pair already separates faster than sigma').
  EXPECT_EQ(pair_collision_time(pair({1, 0, 0}, {-0.1, 0, 0}, 1.0, 0.0)), 0.0);
  EXPECT_EQ(pair_collision_time(pair({1, 0, 0}, {0.0, 0, 0}, 1.0, 0.1)), 0.0);
  EXPECT_EQ(pair_collision_time(pair({1, 0, 0}, {0.3, 0, 0}, 1.0, 0.1)), kNoCollision);
  // Overlapping by rounding and still closing: now.
  EXPECT_EQ(pair_collision_time(pair({1 - 1e-15, 0, 0}, {-1, 0, 0}, 1.0, 0.0)), 0.0);
}

TEST(LsPairCollisionTime, TinyGapsKeepTheirRelativeAccuracy) {
  // Near jamming gaps are 1e-12 of a diameter; the root must not cancel to nothing.
  for (double gap : {1e-6, 1e-9, 1e-12}) {
    const double t = pair_collision_time(pair({1.0 + gap, 0, 0}, {-2.0, 0.3, 0}, 1.0, 0.01));
    // To first order the gap closes at 2 + 0.01.
    EXPECT_NEAR(t, gap / 2.01, 1e-3 * gap / 2.01) << gap;
  }
  // A fast pair far apart, where (-b - sqrt(b^2 - ac)) / a would lose most digits: 1e-12 gap
  // closed at 1e3 takes 1e-15.
  const double t = pair_collision_time(pair({1.0 + 1e-12, 0, 0}, {-1e3, 0, 0}, 1.0, 0.0));
  EXPECT_NEAR(t, 1e-15, 1e-3 * 1e-15);
}

TEST(LsPairCollisionTime, RootIsWhereTheSpheresTouch) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int k = 0; k < 2000; ++k) {
    const GrowingPair p = pair({2 * u(rng), 2 * u(rng), 2 * u(rng)}, {u(rng), u(rng), u(rng)}, 0.5, 0.2 * (1 + u(rng)));
    if (norm2(p.separation) <= p.contact_distance * p.contact_distance) continue;
    const double t = pair_collision_time(p);
    ASSERT_TRUE(t >= 0.0);
    if (t == kNoCollision) continue;
    const double distance = norm(p.separation + p.relative_velocity * t);
    EXPECT_NEAR(distance, p.contact_distance + p.contact_growth_rate * t, 1e-12 * (1 + t));
    // Earlier, apart: halfway there the gap is still open.
    EXPECT_GT(norm(p.separation + p.relative_velocity * (0.5 * t)), p.contact_distance + p.contact_growth_rate * 0.5 * t);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(LsWallCollisionTime, ClosedForms) {
  // Gap 3 - 1 = 2 closing at 1 + 0.5.
  EXPECT_DOUBLE_EQ(wall_collision_time({3.0, 1.0, 1.0, 0.5}), 2.0 / 1.5);
  // Moving away faster than it grows: never; slower: the growth catches up, 2 / (0.5 - 0.25).
  EXPECT_EQ(wall_collision_time({3.0, -1.0, 1.0, 0.5}), kNoCollision);
  EXPECT_DOUBLE_EQ(wall_collision_time({3.0, -0.25, 1.0, 0.5}), 8.0);
  // Touching (or past by rounding) and closing: now.
  EXPECT_EQ(wall_collision_time({1.0, 0.1, 1.0, 0.0}), 0.0);
  EXPECT_EQ(wall_collision_time({1.0 - 1e-15, 0.1, 1.0, 0.0}), 0.0);
}

TEST(LsWallBounce, ReversesTheSpeedInTheFrameOfTheGrowingSurface) {
  // The surface approached at u + r' = 1.5; it must leave at 1.5, so the centre leaves at 2.
  EXPECT_DOUBLE_EQ(wall_bounce_speed(1.0, 0.5), -2.0);
  EXPECT_DOUBLE_EQ(wall_bounce_speed(1.0, 0.0), -1.0);
}

TEST(LsNeighbourhoodExitTime, ClosedForms) {
  EXPECT_DOUBLE_EQ(neighbourhood_exit_time({{0, 0, 0}, {1, 0, 0}, 0.5, 0.0}), 0.5);
  // t = 0.5 - 0.25 t.
  EXPECT_DOUBLE_EQ(neighbourhood_exit_time({{0, 0, 0}, {1, 0, 0}, 0.5, 0.25}), 0.4);
  // At rest, the sphere fills its neighbourhood by growing.
  EXPECT_DOUBLE_EQ(neighbourhood_exit_time({{0, 0, 0}, {0, 0, 0}, 0.5, 0.25}), 2.0);
  EXPECT_EQ(neighbourhood_exit_time({{0, 0, 0}, {0, 0, 0}, 0.5, 0.0}), kNoCollision);
  // Off the anchor and moving back through it: |0.3 - t| = 0.5 at t = 0.8.
  EXPECT_NEAR(neighbourhood_exit_time({{0.3, 0, 0}, {-1, 0, 0}, 0.5, 0.0}), 0.8, 1e-15);
  // At the boundary already: now.
  EXPECT_EQ(neighbourhood_exit_time({{0.5, 0, 0}, {-1, 0, 0}, 0.5, 0.0}), 0.0);
}

TEST(LsCollision, ConservesMomentumAndReflectsTheNormalVelocityAboutTheGrowth) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 vi{u(rng), u(rng), u(rng)}, vj{u(rng), u(rng), u(rng)};
    const Vec3 r = Vec3{u(rng), u(rng), u(rng)} * 0.7;
    if (norm(r) < 0.1) continue;
    const double mi = 1.0 + 0.5 * u(rng), mj = 1.0 + 0.5 * u(rng);
    const double rate = 0.3 * (1 + u(rng));
    const PairCollision c = collide_growing_spheres(vi, vj, r, mi, mj, rate);
    const Vec3 p_before = vi * mi + vj * mj, p_after = c.velocity_i * mi + c.velocity_j * mj;
    EXPECT_NEAR(norm(p_after - p_before), 0.0, 1e-14);
    const Vec3 n = r * (1.0 / norm(r));
    const double un_before = dot(vj - vi, n), un_after = dot(c.velocity_j - c.velocity_i, n);
    EXPECT_NEAR(un_after, 2.0 * rate - un_before, 1e-14);
    // Tangential velocities of each sphere are untouched.
    EXPECT_NEAR(norm((c.velocity_i - vi) - n * dot(c.velocity_i - vi, n)), 0.0, 1e-14);
    EXPECT_NEAR(norm((c.velocity_j - vj) - n * dot(c.velocity_j - vj, n)), 0.0, 1e-14);
    EXPECT_NEAR(c.impulse, mi * mj / (mi + mj) * (un_after - un_before), 1e-14);
  }
}

TEST(LsCollision, WithoutGrowthItIsAnElasticCollision) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 vi{u(rng), u(rng), u(rng)}, vj{u(rng), u(rng), u(rng)};
    const Vec3 r{u(rng) + 2.0, u(rng), u(rng)};
    const double mi = 1.0 + 0.5 * u(rng), mj = 1.0 + 0.5 * u(rng);
    const PairCollision c = collide_growing_spheres(vi, vj, r, mi, mj, 0.0);
    const double e_before = mi * norm2(vi) + mj * norm2(vj), e_after = mi * norm2(c.velocity_i) + mj * norm2(c.velocity_j);
    EXPECT_NEAR(e_after, e_before, 1e-13 * e_before);
  }
}

TEST(LsCollision, TouchingGrowingSpheresPartAfterTheCollision) {
  // Two touching spheres closing at 0.1 while sigma grows at 0.5: afterwards the gap opens at
  // 0.5 + 0.1 - 0.5 = 0.1 (the surfaces' speed reversed).
  const Vec3 r{1, 0, 0};
  const PairCollision c = collide_growing_spheres({0.05, 0, 0}, {-0.05, 0, 0}, r, 1.0, 1.0, 0.5);
  const GrowingPair after{r, c.velocity_j - c.velocity_i, 1.0, 0.5};
  EXPECT_NEAR(pair_approach_rate(after), 0.6, 1e-15);
  EXPECT_EQ(pair_collision_time(after), kNoCollision);
}

TEST(LsOptions, RefusesWhatCannotRun) {
  LsOptions o;
  o.box = {{0, 0, 0}, {1, 1, 1}, {true, true, true}};
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);  // no spheres
  o.relative_diameters.assign(27, 1.0);
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);  // 27 spheres: a side of 3 l, under 3 cells
  o.relative_diameters.assign(400, 1.0);
  o.relative_diameters[7] = -1.0;
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);
  o.relative_diameters[7] = 1.0;
  o.growth_rate = -1e-3;
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);
  o.growth_rate = 1e-3;
  o.initial_packing_fraction = 0.5;  // beyond random sequential addition
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);
  o.initial_packing_fraction = 0.2;
  o.target_packing_fraction = 0.1;  // below the start
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);
  o.target_packing_fraction = 0.0;
  o.jamming_pressure = 0.5;
  EXPECT_THROW(LsPacker{o}, std::invalid_argument);
  o.jamming_pressure = 1e12;
  EXPECT_NO_THROW(LsPacker{o});
}

TEST(LsOptions, ResumeRefusesAStateOfAnotherSystem) {
  LsOptions o;
  o.box = {{0, 0, 0}, {1, 1, 1}, {true, true, true}};
  o.relative_diameters.assign(400, 1.0);
  const LsState st = LsPacker(o).state();
  LsOptions other = o;
  other.box.hi = {1, 1, 2};
  EXPECT_THROW((LsPacker{other, st}), std::invalid_argument);
  LsState overlapping = st;
  overlapping.position[1] = overlapping.position[0];
  EXPECT_THROW((LsPacker{o, overlapping}), std::invalid_argument);
  EXPECT_NO_THROW((LsPacker{o, st}));
}

TEST(LsBoxForPackingFraction, PaperBed) {
  // Sec. 3.2: 10^4 spheres of D = 4 mm, 16 D x 16 D; at phi = 0.64 the height is
  // 10^4 (pi/6) D^3 / (0.64 * 256 D^2) = 31.96 D.
  const std::vector<double> d(10000, 1.0);
  const Box box = box_for_packing_fraction(d, {0.004, 16.0, 0.64, true});
  EXPECT_DOUBLE_EQ(box.length(0), 0.064);
  EXPECT_DOUBLE_EQ(box.length(1), 0.064);
  EXPECT_NEAR(box.length(2), 1e4 * std::numbers::pi / 6.0 * 0.004 / (0.64 * 256.0), 1e-15);
  EXPECT_TRUE(box.periodic[0] && box.periodic[1] && !box.periodic[2]);
  EXPECT_NEAR(1e4 * std::numbers::pi / 6.0 * std::pow(0.004, 3) / box.volume(), 0.64, 1e-14);
}
