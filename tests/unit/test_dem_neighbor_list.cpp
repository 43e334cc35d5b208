// dem::NeighborList against brute force: the same pairs after a build, the rebuild rule firing
// exactly when two particles may have closed in by more than the skin (and never missing a
// touching pair before that), tangential history carried over a rebuild, and group exclusions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "poresift/bed/cell_list.hpp"
#include "poresift/dem/neighbor_list.hpp"
#include "poresift/dem/particles.hpp"

using namespace poresift;
using namespace poresift::dem;

namespace {

struct Cloud {
  bed::Box box;
  std::vector<Vec3> x;
  std::vector<double> r;
  std::vector<std::uint32_t> group;
};

Cloud random_cloud(std::mt19937_64& rng, std::size_t n, std::array<bool, 3> periodic) {
  Cloud c;
  c.box.lo = {0.0, 0.0, 0.0};
  c.box.hi = {0.02, 0.015, 0.025};
  c.box.periodic = periodic;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back({0.02 * u(rng), 0.015 * u(rng), 0.025 * u(rng)});
    c.r.push_back(0.0003 + 0.0009 * u(rng));  // polydisperse, ratio 4
    c.group.push_back(0);
  }
  return c;
}

using PairSet = std::set<std::pair<std::size_t, std::size_t>>;

PairSet brute_force(const Cloud& c, double extra_m, const GroupTable& groups) {
  PairSet out;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    for (std::size_t j = i + 1; j < c.x.size(); ++j) {
      if (!groups.interacts(c.group[i], c.group[j])) continue;
      const double d = norm(bed::minimum_image(c.box, c.x[j] - c.x[i]));
      if (d < c.r[i] + c.r[j] + extra_m) out.insert({i, j});
    }
  return out;
}

PairSet listed(const NeighborList& nl) {
  PairSet out;
  for (std::size_t i = 0; i + 1 < nl.head().size(); ++i)
    for (std::uint32_t k = nl.head()[i]; k < nl.head()[i + 1]; ++k) out.insert({i, nl.neighbors()[k]});
  return out;
}

void wrap(Cloud& c) {
  for (auto& p : c.x)
    for (int a = 0; a < 3; ++a) {
      if (!c.box.periodic[static_cast<std::size_t>(a)]) continue;
      double& v = bed::coordinate(p, a);
      const double len = c.box.length(a);
      v -= len * std::floor(v / len);
    }
}

}  // namespace

TEST(DemNeighborList, MatchesBruteForceAndIsSortedCsr) {
  std::mt19937_64 rng(20260101);
  for (const auto periodic : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{true, true, false},
                              std::array<bool, 3>{false, false, false}}) {
    Cloud c = random_cloud(rng, 600, periodic);
    GroupTable groups;
    NeighborList nl(0.0004);
    nl.build(c.box, c.x, c.r, c.group, groups);
    EXPECT_EQ(listed(nl), brute_force(c, 0.0004, groups));
    // CSR invariants: rows sorted by j > i; first() agrees with head(); reverse index complete.
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      for (std::uint32_t k = nl.head()[i]; k < nl.head()[i + 1]; ++k) {
        EXPECT_EQ(nl.first()[k], i);
        EXPECT_GT(nl.neighbors()[k], i);
        if (k > nl.head()[i]) {
          EXPECT_LT(nl.neighbors()[k - 1], nl.neighbors()[k]);
        }
      }
    }
    std::size_t reverse_total = 0;
    for (std::size_t p = 0; p < c.x.size(); ++p)
      for (std::uint32_t q = nl.reverse_head()[p]; q < nl.reverse_head()[p + 1]; ++q) {
        const std::uint32_t k = nl.reverse_pairs()[q];
        EXPECT_EQ(nl.neighbors()[k], p);
        if (q > nl.reverse_head()[p]) {
          EXPECT_LT(nl.reverse_pairs()[q - 1], k);
        }
        ++reverse_total;
      }
    EXPECT_EQ(reverse_total, nl.pair_count());
  }
}

void walk_and_check(double drift_per_move_over_skin, Vec3 drift_direction, std::size_t expect_rebuilds_at_least) {
  std::mt19937_64 rng(7);
  Cloud c = random_cloud(rng, 400, {true, true, false});
  GroupTable groups;
  const double skin = 0.0004;
  NeighborList nl(skin);
  EXPECT_TRUE(nl.needs_rebuild(c.x));
  nl.build(c.box, c.x, c.r, c.group, groups);
  EXPECT_FALSE(nl.needs_rebuild(c.x));
  std::vector<Vec3> displacement(c.x.size());  // since the last build
  std::normal_distribution<double> step(0.0, 0.03 * skin);
  const Vec3 drift = (drift_per_move_over_skin * skin / norm(drift_direction)) * drift_direction;
  std::size_t rebuilds = 0, kept_past_half_skin = 0;
  for (int move = 0; move < 400; ++move) {
    double max_d2 = 0.0;
    bool beyond = false;
    Vec3 lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      const Vec3 s = drift + Vec3{step(rng), step(rng), step(rng)};
      c.x[i] += s;
      displacement[i] += s;
      max_d2 = std::max(max_d2, norm2(displacement[i]));
      beyond = beyond || norm2(displacement[i]) > nl.allowances2()[i];
      lo = {std::min(lo.x, displacement[i].x), std::min(lo.y, displacement[i].y), std::min(lo.z, displacement[i].z)};
      hi = {std::max(hi.x, displacement[i].x), std::max(hi.y, displacement[i].y), std::max(hi.z, displacement[i].z)};
    }
    wrap(c);
    const bool expected = beyond && norm2(hi - lo) > skin * skin;
    ASSERT_EQ(nl.needs_rebuild(c.x), expected) << "move " << move;
    if (expected) {
      nl.build(c.box, c.x, c.r, c.group, groups);
      ++rebuilds;
      std::fill(displacement.begin(), displacement.end(), Vec3{});
      ASSERT_EQ(listed(nl), brute_force(c, skin, groups)) << "move " << move;
    } else {
      // What the rule promises: every touching pair is still listed.
      if (max_d2 > 0.25 * skin * skin) ++kept_past_half_skin;
      const PairSet touching = brute_force(c, 0.0, groups);
      const PairSet have = listed(nl);
      for (const auto& p : touching) ASSERT_TRUE(have.count(p)) << "missed touching pair at move " << move;
    }
  }
  EXPECT_GE(rebuilds, expect_rebuilds_at_least);  // the walk is long enough to test the rule several times
  // The cloud is dense: nobody is alone, the allowances are the half-skin rule's.
  for (const double a2 : nl.allowances2()) EXPECT_EQ(a2, 0.25 * skin * skin);
  EXPECT_EQ(nl.build_count(), rebuilds + 1);
  // With a drift the half-skin rule alone would have rebuilt at some of these moves.
  if (drift_per_move_over_skin > 0.0) {
    EXPECT_GT(kept_past_half_skin, 10u);
  }
}

TEST(DemNeighborList, RebuildRuleTriggersExactlyWhenNeededInARandomWalk) { walk_and_check(0.0, {0, 0, 1}, 4); }

TEST(DemNeighborList, RebuildRuleTriggersExactlyWhenNeededUnderACommonDrift) {
  walk_and_check(0.02, {0.2, 0.1, -1.0}, 3);
}

// A random cloud of 300 spheres, periodic in x and y, with its list built.
struct ListedCloud {
  Cloud c;
  GroupTable groups;
  NeighborList nl;
};

ListedCloud listed_cloud(std::uint64_t seed, double skin) {
  std::mt19937_64 rng(seed);
  ListedCloud l{random_cloud(rng, 300, {true, true, false}), GroupTable{}, NeighborList(skin)};
  l.nl.build(l.c.box, l.c.x, l.c.r, l.c.group, l.groups);
  return l;
}

TEST(DemNeighborList, TranslationAloneNeverNeedsARebuild) {
  const double skin = 0.0004;
  ListedCloud l = listed_cloud(3, skin);
  Cloud& c = l.c;
  const NeighborList& nl = l.nl;
  for (Vec3& x : c.x) x += Vec3{3.0 * skin, -2.0 * skin, -5.0 * skin};
  wrap(c);
  EXPECT_FALSE(nl.needs_rebuild(c.x));
  // One particle more than the skin off the common motion: now two may have closed in.
  c.x[17] += Vec3{0.0, 0.0, 1.01 * skin};
  wrap(c);
  EXPECT_TRUE(nl.needs_rebuild(c.x));
}

TEST(DemNeighborList, ParticlesThatDoNotMoveCountInTheSpread) {
  // Movers falling together past a bed at rest close in on it: only the movers' displacements
  // are common to them, not to the bed.
  const double skin = 0.0004;
  ListedCloud l = listed_cloud(5, skin);
  Cloud& c = l.c;
  const NeighborList& nl = l.nl;
  std::vector<std::uint32_t> movers;
  for (std::uint32_t i = 0; i < c.x.size(); i += 2) movers.push_back(i);
  for (const std::uint32_t i : movers) c.x[i] += Vec3{0.0, 0.0, -1.2 * skin};
  wrap(c);
  EXPECT_TRUE(nl.needs_rebuild(c.x, movers));  // 1.2 skin against the bed
  std::vector<std::uint32_t> all(c.x.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  for (std::uint32_t i = 1; i < c.x.size(); i += 2) c.x[i] += Vec3{0.0, 0.0, -1.2 * skin};
  wrap(c);
  EXPECT_FALSE(nl.needs_rebuild(c.x, all));  // everything moved together
  EXPECT_FALSE(nl.needs_rebuild(c.x));
}

TEST(DemNeighborList, DisplacementBoundHasTheSpreadAndWhetherAnyonePassedItsAllowance) {
  DisplacementBound u;
  EXPECT_EQ(u.spread2(), 0.0);  // nothing moved
  EXPECT_FALSE(u.beyond_allowance);
  u.add({0.0, 0.0, -3.0}, 10.0);
  u.add_at_rest();
  EXPECT_DOUBLE_EQ(u.spread2(), 9.0);  // a falling column over a bed at rest
  EXPECT_FALSE(u.beyond_allowance);    // 9 <= 10
  DisplacementBound v;
  v.add({1.0, 0.0, 0.0}, 0.5);
  v.add({0.0, -1.0, 2.0}, 100.0);
  EXPECT_TRUE(v.beyond_allowance);
  EXPECT_DOUBLE_EQ(v.spread2(), 1.0 + 1.0 + 4.0);
  DisplacementBound w = u;
  w.merge(v);
  EXPECT_TRUE(w.beyond_allowance);
  EXPECT_DOUBLE_EQ(w.spread2(), 1.0 + 1.0 + 25.0);  // x in [0, 1], y in [-1, 0], z in [-3, 2]
}

// A layer of touching spheres (every one has a listed partner) in a periodic box, and spheres
// above it: what a settled bed with a few spheres thrown up by impacts looks like to the list.
Cloud layer_with_spheres_above(double r, std::vector<Vec3> above) {
  Cloud c;
  c.box.lo = {0.0, 0.0, 0.0};
  c.box.hi = {0.03, 0.03, 0.1};
  c.box.periodic = {true, true, false};
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j) c.x.push_back({(2 * i + 1) * r, (2 * j + 1) * r, r});
  for (const Vec3& p : above) c.x.push_back(p);
  c.r.assign(c.x.size(), r);
  c.group.assign(c.x.size(), 0);
  return c;
}

// A sphere far from all others gets an allowance of half its gap to the nearest (here capped by
// what lies beyond the block searched, at least r_max + skin); walked onto the layer it must
// never touch a sphere it is not listed with.
TEST(DemNeighborList, ALoneSphereMayGoFartherAndIsListedBeforeItTouches) {
  const double r = 0.001, skin = 0.0004;
  Cloud c = layer_with_spheres_above(r, {{0.015, 0.015, 0.06}});  // 58 mm above the layer
  GroupTable groups;
  NeighborList nl(skin);
  nl.build(c.box, c.x, c.r, c.group, groups);
  const std::size_t lone = c.x.size() - 1;
  EXPECT_GE(std::sqrt(nl.allowances2()[lone]), 0.999 * (r + skin));
  for (std::size_t i = 0; i < lone; ++i) EXPECT_EQ(nl.allowances2()[i], 0.25 * skin * skin);
  // Down at 0.1 skin per move until it has been touching the layer for a while; it is the only
  // sphere that moves, so its pairs are the ones at risk.
  std::size_t rebuilds = 0, touching_moves = 0;
  double fell_before_first_rebuild = 0.0;
  for (int move = 0; move < 4000 && touching_moves < 20; ++move) {
    c.x[lone].z -= 0.1 * skin;
    if (nl.needs_rebuild(c.x)) {
      if (rebuilds == 0) fell_before_first_rebuild = 0.06 - c.x[lone].z;
      nl.build(c.box, c.x, c.r, c.group, groups);
      ++rebuilds;
    }
    bool lone_touches = false;
    for (std::size_t j = 0; j < lone; ++j) {
      if (norm(bed::minimum_image(c.box, c.x[j] - c.x[lone])) >= c.r[j] + c.r[lone]) continue;
      lone_touches = true;
      ASSERT_LT(nl.find(j, lone), nl.pair_count()) << "missed touching pair at move " << move;
    }
    touching_moves += lone_touches;
  }
  EXPECT_EQ(touching_moves, 20u);  // it reached the layer
  // Its first rebuild came after r + skin (3.5 skins) of fall, not after skin/2 (nor after the
  // skin, where the spread of the displacements alone would have stopped it).
  EXPECT_GT(fell_before_first_rebuild, 3.0 * skin);
}

// Two thrown-up spheres 2 mm apart (gap 2 mm, far more than the skin): each may move half that
// gap; flying at each other they are listed before they touch.
TEST(DemNeighborList, TwoSpheresAloneShareTheirGap) {
  const double r = 0.001, skin = 0.0004;
  Cloud c = layer_with_spheres_above(r, {{0.010, 0.015, 0.05}, {0.014, 0.015, 0.05}});
  GroupTable groups;
  NeighborList nl(skin);
  nl.build(c.box, c.x, c.r, c.group, groups);
  const std::size_t a = c.x.size() - 2, b = c.x.size() - 1;
  EXPECT_NEAR(std::sqrt(nl.allowances2()[a]), 0.001, 1e-12);
  EXPECT_NEAR(std::sqrt(nl.allowances2()[b]), 0.001, 1e-12);
  std::size_t rebuilds = 0;
  bool touched = false;
  for (int move = 0; move < 200 && !touched; ++move) {
    c.x[a].x += 0.05 * skin;
    c.x[b].x -= 0.05 * skin;
    if (nl.needs_rebuild(c.x)) {
      nl.build(c.box, c.x, c.r, c.group, groups);
      ++rebuilds;
    }
    if (norm(c.x[b] - c.x[a]) < 2.0 * r) {
      touched = true;
      EXPECT_LT(nl.find(a, b), nl.pair_count()) << "touching but not listed at move " << move;
    }
  }
  EXPECT_TRUE(touched);
  EXPECT_GE(rebuilds, 1u);
}

TEST(DemNeighborList, HistorySurvivesRebuild) {
  std::mt19937_64 rng(99);
  Cloud c = random_cloud(rng, 500, {true, true, true});
  GroupTable groups;
  NeighborList nl(0.0005);
  nl.build(c.box, c.x, c.r, c.group, groups);
  auto tag = [](std::size_t i, std::size_t j) { return Vec3{static_cast<double>(i), static_cast<double>(j), 1.0}; };
  for (std::size_t k = 0; k < nl.pair_count(); ++k) nl.history()[k] = tag(nl.first()[k], nl.neighbors()[k]);
  const PairSet before = listed(nl);
  std::normal_distribution<double> step(0.0, 0.0002);
  for (auto& p : c.x) p += Vec3{step(rng), step(rng), step(rng)};
  wrap(c);
  nl.build(c.box, c.x, c.r, c.group, groups);
  std::size_t kept = 0, fresh = 0;
  for (std::size_t k = 0; k < nl.pair_count(); ++k) {
    const std::size_t i = nl.first()[k], j = nl.neighbors()[k];
    if (before.count({i, j})) {
      EXPECT_EQ(nl.history()[k], tag(i, j));
      ++kept;
    } else {
      EXPECT_EQ(nl.history()[k], Vec3{});
      ++fresh;
    }
    EXPECT_EQ(nl.find(j, i), k);
  }
  EXPECT_GT(kept, 100u);
  EXPECT_GT(fresh, 10u);
}

TEST(DemNeighborList, ExcludedAndFrozenGroupPairsAreNotListed) {
  std::mt19937_64 rng(3);
  Cloud c = random_cloud(rng, 500, {true, true, true});
  GroupTable groups;
  const std::uint32_t bed = groups.add({"bed", true});
  const std::uint32_t fines = groups.add({"fines", false});
  groups.exclude(fines, fines);
  for (std::size_t i = 0; i < c.x.size(); ++i) c.group[i] = i % 3 == 0 ? bed : (i % 3 == 1 ? fines : 0);
  EXPECT_FALSE(groups.interacts(bed, bed));      // both frozen
  EXPECT_FALSE(groups.interacts(fines, fines));  // excluded
  EXPECT_TRUE(groups.interacts(bed, fines));
  EXPECT_TRUE(groups.interacts(0, bed));
  NeighborList nl(0.0004);
  nl.build(c.box, c.x, c.r, c.group, groups);
  const PairSet have = listed(nl);
  EXPECT_EQ(have, brute_force(c, 0.0004, groups));
  for (const auto& [i, j] : have) {
    EXPECT_FALSE(c.group[i] == bed && c.group[j] == bed);
    EXPECT_FALSE(c.group[i] == fines && c.group[j] == fines);
  }
  EXPECT_GT(have.size(), 50u);
}

TEST(DemNeighborList, RefusesNonPositiveSkin) {
  EXPECT_THROW(NeighborList(0.0), std::invalid_argument);
  EXPECT_THROW(NeighborList(-1.0), std::invalid_argument);
}

// 30 spheres of D = 5 mm among 4000 of D/50, randomly placed, x-y periodic, sizes interleaved.
static Cloud size_ratio_fifty_cloud() {
  std::mt19937_64 rng(50);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Cloud c;
  c.box = {{0, 0, 0}, {0.03, 0.03, 0.03}, {true, true, false}};
  for (std::size_t i = 0; i < 4030; ++i) {
    c.x.push_back({0.03 * u(rng), 0.03 * u(rng), 0.03 * u(rng)});
    c.r.push_back(i % 134 == 0 ? 0.0025 : 0.0025 / 50 * (0.8 + 0.4 * u(rng)));
    c.group.push_back(0);
  }
  return c;
}

TEST(DemNeighborList, SizeRatioFiftyMatchesBruteForce) {
  // The size-class search (one grid per factor 2 in radius, point queries into the larger
  // classes' grids) finds exactly the brute-force pairs, in (i, j) order.
  const Cloud c = size_ratio_fifty_cloud();
  GroupTable groups;
  NeighborList nl(0.0002);
  nl.build(c.box, c.x, c.r, c.group, groups);
  const PairSet expected = brute_force(c, 0.0002, groups);
  EXPECT_EQ(listed(nl), expected);
  ASSERT_EQ(nl.pair_count(), expected.size());
  for (std::size_t k = 1; k < nl.pair_count(); ++k) {
    const auto a = std::make_pair(nl.first()[k - 1], nl.neighbors()[k - 1]);
    const auto b = std::make_pair(nl.first()[k], nl.neighbors()[k]);
    EXPECT_LT(a, b);
  }
  std::size_t big_small = 0;
  for (const auto& [i, j] : expected) big_small += (c.r[i] > 0.001) != (c.r[j] > 0.001);
  EXPECT_GT(big_small, 100u);  // the cross-class pairs are exercised
}

TEST(DemNeighborList, SizeClassTasksInATeamGiveTheSameList) {
  // The size classes' grids and queries are OpenMP tasks; inside a team's single (as
  // dem::Simulation builds) the other thread runs some of them. The list must be the one thread's.
  const Cloud c = size_ratio_fifty_cloud();
  GroupTable groups;
  NeighborList alone(0.0002), team(0.0002);
  alone.build(c.box, c.x, c.r, c.group, groups);
#pragma omp parallel num_threads(2)
#pragma omp single
  team.build(c.box, c.x, c.r, c.group, groups);
  ASSERT_EQ(team.pair_count(), alone.pair_count());
  EXPECT_TRUE(std::equal(alone.first().begin(), alone.first().end(), team.first().begin()));
  EXPECT_TRUE(std::equal(alone.neighbors().begin(), alone.neighbors().end(), team.neighbors().begin()));
  EXPECT_TRUE(std::equal(alone.head().begin(), alone.head().end(), team.head().begin()));
}
