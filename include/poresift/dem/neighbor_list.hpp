#pragma once
// A Verlet neighbour list with a skin for the DEM force loop (HOOMD-blue NeighborList).
//
// Contents: every pair i < j of particles whose groups interact (GroupTable::interacts) with
// minimum-image centre distance d_ij < r_i + r_j + skin at the time of the build, found with
// bed::CellList (margin = skin; periodic axes by minimum image): one grid when the radii lie
// within a factor 2, else one grid per size class (factor 2 apart) and point queries into the
// grids of larger spheres, so that size ratios of 50 and more cost no more than a bed of equal
// spheres (neighbor_list.cpp). The size classes' grids and queries are OpenMP tasks: called
// from a team's `omp single` (dem::Simulation), the other threads share the work at its barrier;
// the list does not depend on who found which pair (the pairs are sorted after).
//
// Rebuild rule: let u_i be particle i's displacement since the build and a_i an allowance such
// that every pair left out of the list had d_ij - r_i - r_j >= a_i + a_j at the build. While
// every |u_i| <= a_i no left-out pair can be touching (its distance shrank by at most
// |u_i| + |u_j|). a_i = skin/2 for every particle is the half-skin rule of HOOMD-blue and
// LAMMPS's `neigh_modify check yes`. A particle without a listed partner may have more: with
// g_i its gap to the nearest other sphere (at least the skin), a_i = max(skin, g_i) / 2 is safe
// for every pair, since gap_ij >= max(skin, g_i, g_j) >= a_i + a_j. dem::NeighborList finds g_i
// (bounded below by what lies beyond two cells of edge 2 r_max + skin) when such particles are
// few (at most 1/16 of them), so that a sphere thrown up from a bed in ballistic
// flight (the last impacts of a settling bed throw some up to 60 D high) no longer rebuilds
// the list every few steps on its own. Independently, a left-out pair cannot be touching while
// |u_i - u_j| <= skin for all pairs, and the diagonal of the box holding every u_i bounds that:
// a column falling as one body, or a bed sinking as it compacts, is safe by this bound long
// after the first. The list is rebuilt only when both tests fail (DisplacementBound, one pass
// over the displacements, folded into dem::Simulation's drift).
//
// Storage, flat (compressed sparse rows, HOOMD `head_list[i] + n`): particle i's partners j > i
// are neighbors()[head()[i] + n] for n < head()[i + 1] - head()[i], sorted by j, so the flat
// pair index k runs over pairs in (i, j) order. For the reduction of pair forces per particle
// the list also stores, for each particle p, the pairs in which it is the j side, in increasing
// k (= increasing i): reverse_pairs()[reverse_head()[p] + n].
//
// Tangential history: one Vec3 per pair (history()[k]). A rebuild carries each surviving
// pair's history over: old and new lists are both sorted by (i, j), so one merge per particle
// finds each new pair's old entry (new pairs start at zero). Pairs that dropped out of the
// list cannot have been touching (see the rule above), and their history, zeroed by the
// contact law when the spheres separated, is not needed.
//
// Cost: a rebuild allocates (the cell list); the step loop between rebuilds does not.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::dem {

// The minimum-image difference in a box for differences already within one box length on each
// periodic axis (both points wrapped into the box, or moved less than half a box since): one
// conditional shift per axis, as bed::CellList does it. Bounded axes are left alone. The one
// minimum image of the engines: dem::Simulation's pairs and the fines engine's contacts (its
// vectorised kernels apply nearest() to the axes' length() and half()).
class MinimumImage {
 public:
  MinimumImage() = default;
  explicit MinimumImage(const bed::Box& box) noexcept;
  Vec3 operator()(Vec3 d) const noexcept {
    return {nearest(d.x, half_[0], length_[0]), nearest(d.y, half_[1], length_[1]), nearest(d.z, half_[2], length_[2])};
  }
  // One axis: d shifted by the box length when it is more than half of one away (a ?: on doubles,
  // a blend in a vectorised loop).
  static double nearest(double d, double half, double length) noexcept {
    return d > half ? d - length : (d < -half ? d + length : d);
  }
  // The box length of an axis (0 if bounded) and half of it (+inf if bounded: never shifted).
  double length(int axis) const noexcept { return length_[static_cast<std::size_t>(axis)]; }
  double half(int axis) const noexcept { return half_[static_cast<std::size_t>(axis)]; }

 private:
  // Bounded axes: half = +inf, so that no shift ever happens.
  double length_[3] = {0.0, 0.0, 0.0};
  double half_[3] = {0.0, 0.0, 0.0};
};

// What the rebuild rule needs to know of the displacements since the last build, gathered in
// one pass (and merged across threads: or, min and max only, so independent of the split).
struct DisplacementBound {
  static constexpr double kEmpty = 1e300;  // lo > hi: nothing added
  bool beyond_allowance = false;           // some |u_i| > a_i
  Vec3 lo{kEmpty, kEmpty, kEmpty};         // componentwise min of the u_i
  Vec3 hi{-kEmpty, -kEmpty, -kEmpty};      // and max

  void add(const Vec3& u, double allowance2) noexcept {
    beyond_allowance |= norm2(u) > allowance2;
    at(u);
  }
  // A particle that never moves (frozen): u = 0, within any allowance, but part of the spread.
  void add_at_rest() noexcept { at(Vec3{}); }
  void merge(const DisplacementBound& o) noexcept {
    beyond_allowance |= o.beyond_allowance;
    at(o.lo);
    at(o.hi);
  }
  // The squared diagonal of the box holding the u_i: a bound on every |u_i - u_j|^2.
  double spread2() const noexcept { return lo.x > hi.x ? 0.0 : norm2(hi - lo); }

 private:
  void at(const Vec3& u) noexcept {
    lo = {std::min(lo.x, u.x), std::min(lo.y, u.y), std::min(lo.z, u.z)};
    hi = {std::max(hi.x, u.x), std::max(hi.y, u.y), std::max(hi.z, u.z)};
  }
};

class NeighborList {
 public:
  NeighborList() = default;
  // skin_m > 0 (throws std::invalid_argument otherwise).
  explicit NeighborList(double skin_m);

  // Builds the list for these particles (positions wrapped into the box on periodic axes),
  // carrying the tangential history of pairs already listed over to the new list.
  void build(const bed::Box& box, std::span<const Vec3> position_m, std::span<const double> radius_m,
             std::span<const std::uint32_t> group, const GroupTable& groups);

  // The rebuild rule (above) over the displacements of `movers` (all particles when empty) since
  // the last build; the other particles count as not moved (u = 0: a bed at rest under a
  // falling cloud is part of the spread). Always true before the first build.
  bool needs_rebuild(std::span<const Vec3> position_m, std::span<const std::uint32_t> movers = {}) const noexcept;
  // The same test in pieces, for an integrator that folds it into its drift loop: u_i is the
  // minimum-image difference of position i from reference_positions()[i] (empty reference: no
  // list built yet), added to a DisplacementBound with allowances2()[i] (a_i^2).
  std::span<const Vec3> reference_positions() const noexcept { return built_at_; }
  std::span<const double> allowances2() const noexcept { return allowance2_; }
  bool must_rebuild(const DisplacementBound& u) const noexcept {
    return u.beyond_allowance && u.spread2() > skin_m_ * skin_m_;
  }

  double skin() const noexcept { return skin_m_; }
  std::size_t build_count() const noexcept { return builds_; }
  std::size_t particle_count() const noexcept { return head_.empty() ? 0 : head_.size() - 1; }
  std::size_t pair_count() const noexcept { return pair_j_.size(); }

  std::span<const std::uint32_t> head() const noexcept { return head_; }         // N + 1 offsets
  std::span<const std::uint32_t> neighbors() const noexcept { return pair_j_; }  // j of pair k
  std::span<const std::uint32_t> first() const noexcept { return pair_i_; }      // i of pair k
  std::span<const std::uint32_t> reverse_head() const noexcept { return reverse_head_; }    // N + 1
  std::span<const std::uint32_t> reverse_pairs() const noexcept { return reverse_pairs_; }  // k
  std::span<Vec3> history() noexcept { return history_; }
  std::span<const Vec3> history() const noexcept { return history_; }

  // Pair index of (i, j) (either order), or pair_count() when not listed. Binary search.
  std::size_t find(std::size_t i, std::size_t j) const noexcept;

  // Renames the particles: particle p becomes new_index[p] (a permutation of 0 ... N-1). The
  // list keeps its pairs, springs and reference positions and stays sorted by (i, j); a pair
  // whose two ends swap sides gets its spring negated, because a spring is stored as seen from
  // i (v_t of i relative to j) and the law is antisymmetric in (i, j) (LAMMPS fix neigh/history
  // stores the partner's copy negated for the same reason). What dem::Simulation's spatial sort
  // uses; the list is as valid as before (the half-skin rule does not care about names).
  void relabel(std::span<const std::uint32_t> new_index);

  // Radii within this factor share one grid; beyond it the search splits spheres into size
  // classes (neighbor_list.cpp find_pairs_by_size_class).
  static constexpr double kSizeClassRatio = 2.0;

 private:
  template <class Keep>
  void find_pairs_by_size_class(const bed::Box& box, std::span<const Vec3> position_m, std::span<const double> radius_m,
                                double r_max, Keep& keep);
  void sort_pairs(std::size_t n);
  void index_pairs(std::size_t n);
  void set_allowances(const bed::Box& box, std::span<const Vec3> position_m, std::span<const double> radius_m, double r_max);

  double skin_m_ = 0.0;
  std::size_t builds_ = 0;
  MinimumImage image_;
  std::vector<std::uint32_t> head_;
  std::vector<std::uint32_t> pair_i_;
  std::vector<std::uint32_t> pair_j_;
  std::vector<Vec3> history_;
  std::vector<std::uint32_t> reverse_head_;
  std::vector<std::uint32_t> reverse_pairs_;
  std::vector<Vec3> built_at_;  // positions at the last build
  std::vector<double> allowance2_;  // a_i^2 (the rebuild rule above)
  // set_allowances' scratch: the spheres without partners, and a grid (cell of each sphere,
  // the spheres of each cell).
  std::vector<std::uint32_t> alone_, sphere_cell_, cell_start_, cell_members_;
  // Scratch kept between builds so that their capacity is reused.
  std::vector<std::uint32_t> old_head_;
  std::vector<std::uint32_t> old_j_;
  std::vector<Vec3> old_history_;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> task_pairs_;  // find_pairs_by_size_class
  std::vector<std::uint32_t> sort_start_;
  std::vector<std::uint32_t> sort_by_i_;
};

}  // namespace poresift::dem
