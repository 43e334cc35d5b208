#include "poresift/dem/neighbor_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "poresift/bed/cell_list.hpp"

namespace poresift::dem {

namespace {

struct PairIndices {
  std::size_t i, j;
};

// A cell list's pairs, sorted by (i, j), as indices alone (their branch vectors left uncomputed).
std::vector<PairIndices> pair_indices(const bed::CellList& cells) {
  return cells.pairs_as<PairIndices>([](const bed::NeighbourPair& q) { return PairIndices{q.i, q.j}; });
}

}  // namespace

MinimumImage::MinimumImage(const bed::Box& box) noexcept {
  for (int a = 0; a < 3; ++a) {
    const auto s = static_cast<std::size_t>(a);
    if (box.periodic[s]) {
      length_[s] = box.length(a);
      half_[s] = 0.5 * length_[s];
    } else {
      length_[s] = 0.0;
      half_[s] = std::numeric_limits<double>::infinity();
    }
  }
}

NeighborList::NeighborList(double skin_m) : skin_m_(skin_m) {
  if (!(skin_m > 0.0) || !std::isfinite(skin_m)) {
    throw std::invalid_argument("NeighborList: skin must be finite and > 0 m (got " + std::to_string(skin_m) + ")");
  }
}

void NeighborList::build(const bed::Box& box, std::span<const Vec3> position_m, std::span<const double> radius_m,
                         std::span<const std::uint32_t> group, const GroupTable& groups) {
  const std::size_t n = position_m.size();
  if (n >= std::numeric_limits<std::uint32_t>::max()) throw std::length_error("NeighborList: too many particles");
  image_ = MinimumImage(box);

  // Keep the old list for the history merge.
  old_head_.swap(head_);
  old_j_.swap(pair_j_);
  old_history_.swap(history_);
  const bool have_old = old_head_.size() == n + 1;

  head_.assign(n + 1, 0);
  pair_i_.clear();
  pair_j_.clear();
  const auto keep = [&](std::size_t i, std::size_t j) {
    if (!groups.interacts(group[i], group[j])) return;
    pair_i_.push_back(static_cast<std::uint32_t>(i));
    pair_j_.push_back(static_cast<std::uint32_t>(j));
  };
  double r_min = std::numeric_limits<double>::infinity(), r_max = 0.0;
  for (double r : radius_m) {
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
  }
  if (n == 0 || !(r_max > kSizeClassRatio * r_min)) {
    for (const PairIndices& p : pair_indices(bed::CellList(box, position_m, radius_m, skin_m_))) keep(p.i, p.j);
  } else {
    find_pairs_by_size_class(box, position_m, radius_m, r_max, keep);
    sort_pairs(n);
  }
  index_pairs(n);

  // History: merge the (i, j)-sorted old and new rows of each particle.
  history_.assign(pair_j_.size(), Vec3{});
  if (have_old) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t a = old_head_[i];
      const std::uint32_t a_end = old_head_[i + 1];
      for (std::uint32_t k = head_[i]; k < head_[i + 1] && a < a_end; ++k) {
        while (a < a_end && old_j_[a] < pair_j_[k]) ++a;
        if (a < a_end && old_j_[a] == pair_j_[k]) history_[k] = old_history_[a++];
      }
    }
  }

  built_at_.assign(position_m.begin(), position_m.end());
  set_allowances(box, position_m, radius_m, r_max);
  ++builds_;
}

// Written here, not with bed::CellList: the search is for the nearest sphere of a few spheres
// out to two cells, with a bound for everything beyond, which CellList's pair enumeration does
// not give.
void NeighborList::set_allowances(const bed::Box& box, std::span<const Vec3> position_m, std::span<const double> radius_m,
                                  double r_max) {
  const std::size_t n = position_m.size();
  allowance2_.assign(n, 0.25 * skin_m_ * skin_m_);
  // The spheres without a listed partner: every other is more than the skin away (or in a group
  // it never meets, which only makes the bound below conservative).
  std::vector<std::uint32_t>& alone = alone_;
  alone.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (head_[i + 1] == head_[i] && reverse_head_[i + 1] == reverse_head_[i]) alone.push_back(static_cast<std::uint32_t>(i));
  // Many of them (a falling lattice): their neighbours fall with them and the spread of the
  // displacements is the test that helps; not worth a search each.
  if (alone.empty() || alone.size() > n / 16) return;
  const double cell = 2.0 * r_max + skin_m_;
  constexpr int kReach = 2;  // the block searched: a sphere's cell and 2 on each side
  std::array<std::size_t, 3> cells{};
  std::array<double, 3> lo{}, edge{};
  double min_edge = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    double x_lo = bed::coordinate(box.lo, a), x_hi = bed::coordinate(box.hi, a);
    if (!box.periodic[a]) {  // bounded axes: the particles' extent (some may be outside the box)
      x_lo = std::numeric_limits<double>::infinity();
      x_hi = -x_lo;
      for (const Vec3& p : position_m) {
        x_lo = std::min(x_lo, bed::coordinate(p, a));
        x_hi = std::max(x_hi, bed::coordinate(p, a));
      }
      if (!std::isfinite(x_hi - x_lo)) return;
    }
    const double extent = x_hi - x_lo;
    cells[a] = box.periodic[a] ? static_cast<std::size_t>(extent / cell) : static_cast<std::size_t>(extent / cell) + 1;
    // A periodic axis of fewer than 2 kReach + 1 cells: the block would wrap onto itself.
    if (box.periodic[a] && cells[a] < 2 * kReach + 1) return;
    lo[a] = x_lo;
    edge[a] = box.periodic[a] ? extent / static_cast<double>(cells[a]) : cell;
    min_edge = std::min(min_edge, edge[a]);
  }
  const std::size_t total = cells[0] * cells[1] * cells[2];
  if (total > 8 * n + 4096) return;  // a sparse cloud: not worth the memory, keep skin/2
  std::array<std::size_t, 3> at{};
  const auto cell_of = [&](const Vec3& p) {
    for (int a = 0; a < 3; ++a) {
      const double f = (bed::coordinate(p, a) - lo[a]) / edge[a];
      at[a] = static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(cells[a] - 1)));
    }
    return (at[2] * cells[1] + at[1]) * cells[0] + at[0];
  };
  // The spheres of each cell (counting sort).
  cell_start_.assign(total + 1, 0);
  cell_members_.resize(n);
  std::vector<std::uint32_t>& cell_index = sphere_cell_;  // each sphere's, computed once
  cell_index.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_index[i] = static_cast<std::uint32_t>(cell_of(position_m[i]));
    ++cell_start_[cell_index[i] + 1];
  }
  for (std::size_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_members_[fill[cell_index[i]]++] = static_cast<std::uint32_t>(i);
  }
  for (const std::uint32_t i : alone) {
    cell_of(position_m[i]);
    const std::array<std::size_t, 3> home = at;
    // Everything outside the block is at least kReach cells away along some axis.
    double gap = kReach * min_edge - radius_m[i] - r_max;
    for (int dz = -kReach; dz <= kReach; ++dz)
      for (int dy = -kReach; dy <= kReach; ++dy)
        for (int dx = -kReach; dx <= kReach; ++dx) {
          const int d[3] = {dx, dy, dz};
          std::size_t c[3];
          bool inside = true;
          for (int a = 0; a < 3 && inside; ++a) {
            const auto k = static_cast<std::ptrdiff_t>(home[a]) + d[a];
            const auto len = static_cast<std::ptrdiff_t>(cells[a]);
            if (box.periodic[a]) c[a] = static_cast<std::size_t>((k + len) % len);
            else if (k >= 0 && k < len) c[a] = static_cast<std::size_t>(k);
            else inside = false;
          }
          if (!inside) continue;
          const std::size_t cc = (c[2] * cells[1] + c[1]) * cells[0] + c[0];
          for (std::uint32_t m = cell_start_[cc]; m < cell_start_[cc + 1]; ++m) {
            const std::uint32_t j = cell_members_[m];
            if (j == i) continue;
            gap = std::min(gap, norm(image_(position_m[j] - position_m[i])) - radius_m[i] - radius_m[j]);
          }
        }
    // gap_ij >= max(skin, gap_i, gap_j) >= a_i + a_j for every left-out pair (neighbor_list.hpp).
    const double a = 0.5 * std::max(skin_m_, gap);
    allowance2_[i] = a * a;
  }
}

// head_ from the (i, j)-sorted pair_i_, and the reverse index: for each p the pairs (i < p, p),
// in increasing k (a counting sort by j that visits k in order keeps each row sorted).
void NeighborList::index_pairs(std::size_t n) {
  head_.assign(n + 1, 0);
  for (const std::uint32_t i : pair_i_) ++head_[i + 1];
  for (std::size_t i = 0; i < n; ++i) head_[i + 1] += head_[i];
  reverse_head_.assign(n + 1, 0);
  for (const std::uint32_t j : pair_j_) ++reverse_head_[j + 1];
  for (std::size_t p = 0; p < n; ++p) reverse_head_[p + 1] += reverse_head_[p];
  reverse_pairs_.resize(pair_j_.size());
  std::vector<std::uint32_t> fill(reverse_head_.begin(), reverse_head_.end() - 1);
  for (std::size_t k = 0; k < pair_j_.size(); ++k) reverse_pairs_[fill[pair_j_[k]]++] = static_cast<std::uint32_t>(k);
}

void NeighborList::relabel(std::span<const std::uint32_t> new_index) {
  const std::size_t n = particle_count();
  if (new_index.size() != n) throw std::invalid_argument("NeighborList::relabel: the renaming has the wrong length");
  // Sort (new i, new j) keys carrying the old pair index, then gather.
  std::vector<std::uint64_t> key(pair_i_.size());
  std::vector<std::uint32_t> from(pair_i_.size());
  for (std::size_t k = 0; k < key.size(); ++k) {
    const std::uint32_t a = new_index[pair_i_[k]], b = new_index[pair_j_[k]];
    key[k] = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
    from[k] = static_cast<std::uint32_t>(k);
  }
  std::sort(from.begin(), from.end(), [&](std::uint32_t p, std::uint32_t q) { return key[p] < key[q]; });
  old_history_.resize(history_.size());
  for (std::size_t k = 0; k < from.size(); ++k) {
    const std::uint32_t o = from[k];
    const bool swapped = new_index[pair_i_[o]] > new_index[pair_j_[o]];
    old_history_[k] = swapped ? -history_[o] : history_[o];
  }
  history_.swap(old_history_);
  for (std::size_t k = 0; k < from.size(); ++k) {
    pair_i_[k] = static_cast<std::uint32_t>(key[from[k]] >> 32);
    pair_j_[k] = static_cast<std::uint32_t>(key[from[k]] & 0xffffffffu);
  }
  index_pairs(n);
  std::vector<Vec3> at(built_at_.size());
  for (std::size_t p = 0; p < built_at_.size(); ++p) at[new_index[p]] = built_at_[p];
  built_at_.swap(at);
  std::vector<double> allowance(allowance2_.size());
  for (std::size_t p = 0; p < allowance2_.size(); ++p) allowance[new_index[p]] = allowance2_[p];
  allowance2_.swap(allowance);
}

// A single grid has cells as wide as the largest spheres' cutoff; with spheres 50 times smaller
// each cell would hold ~1e5 of them and the search would compare all of them with each other.
// So spheres are split into size classes (radii within a factor kSizeClassRatio), each class
// gets a grid of its own sized for it, pairs within a class come from its grid, and each sphere
// finds its partners in every class of larger spheres by a point query on that class's grid
// (LAMMPS `neighbor multi`, Intveld et al., Comput. Phys. Commun. 271 (2022) 108171, in spirit).
template <class Keep>
void NeighborList::find_pairs_by_size_class(const bed::Box& box, std::span<const Vec3> position_m,
                                            std::span<const double> radius_m, double r_max, Keep& keep) {
  const std::size_t n = position_m.size();
  // Class c holds r in (r_max / ratio^(c+1), r_max / ratio^c].
  std::vector<std::size_t> class_of(n);
  std::size_t n_classes = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double levels = std::floor(std::log(r_max / radius_m[i]) / std::log(kSizeClassRatio));
    class_of[i] = static_cast<std::size_t>(std::max(0.0, levels));
    n_classes = std::max(n_classes, class_of[i] + 1);
  }
  std::vector<std::vector<std::size_t>> members(n_classes);
  for (std::size_t i = 0; i < n; ++i) members[class_of[i]].push_back(i);
  // OpenMP tasks: each class's grid and its pairs, then the queries of the smaller spheres in
  // chunks. Run inside a team's `omp single`, the team's other threads take tasks at its barrier
  // (a rebuild of a polydisperse bed is a serial stretch otherwise); on one thread they run as
  // they are created. Each task keeps its pairs apart; sort_pairs orders the union, so neither
  // the tasks' order nor their threads change the list.
  struct Found {
    std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs;  // task_pairs_: capacity kept between builds
    std::exception_ptr failure;
  };
  constexpr std::size_t kQueryChunks = 4;
  if (task_pairs_.size() < n_classes + kQueryChunks) task_pairs_.resize(n_classes + kQueryChunks);
  std::vector<Found> found;
  found.reserve(n_classes + kQueryChunks);
  for (std::size_t t = 0; t < n_classes + kQueryChunks; ++t) {
    task_pairs_[t].clear();
    found.push_back({task_pairs_[t], nullptr});
  }
  std::vector<std::unique_ptr<bed::CellList>> grids(n_classes);
  const auto guarded = [](Found& f, const auto& work) {
    try {
      work();
    } catch (...) {
      f.failure = std::current_exception();
    }
  };
  for (std::size_t c = 0; c < n_classes; ++c) {
#pragma omp task default(shared) firstprivate(c)
    guarded(found[c], [&, c] {
      std::vector<Vec3> x;
      std::vector<double> r;
      for (const std::size_t i : members[c]) {
        x.push_back(position_m[i]);
        r.push_back(radius_m[i]);
      }
      grids[c] = std::make_unique<bed::CellList>(box, x, r, skin_m_);
      for (const PairIndices& p : pair_indices(*grids[c])) {
        const std::size_t a = members[c][p.i], b = members[c][p.j];
        found[c].pairs.emplace_back(static_cast<std::uint32_t>(std::min(a, b)), static_cast<std::uint32_t>(std::max(a, b)));
      }
    });
  }
#pragma omp taskwait
  for (const Found& f : found)
    if (f.failure) std::rethrow_exception(f.failure);
  std::vector<std::size_t> smaller;  // the spheres of classes 1, 2, ...
  for (std::size_t c = 1; c < n_classes; ++c) smaller.insert(smaller.end(), members[c].begin(), members[c].end());
  for (std::size_t chunk = 0; chunk < kQueryChunks; ++chunk) {
#pragma omp task default(shared) firstprivate(chunk)
    guarded(found[n_classes + chunk], [&, chunk] {
      Found& out = found[n_classes + chunk];
      std::vector<bed::PointNeighbour> near;
      const std::size_t begin = smaller.size() * chunk / kQueryChunks;
      const std::size_t end = smaller.size() * (chunk + 1) / kQueryChunks;
      for (std::size_t s = begin; s < end; ++s) {
        const std::size_t i = smaller[s];
        for (std::size_t large = 0; large < class_of[i]; ++large) {
          if (members[large].empty()) continue;
          // |x_i - c_j| < r_j + r_i + skin, in any order (sort_pairs orders them).
          grids[large]->within(position_m[i], radius_m[i] + skin_m_, near, bed::CellList::NeighbourOrder::any);
          for (const auto& q : near) {
            const std::size_t j = members[large][q.index];
            out.pairs.emplace_back(static_cast<std::uint32_t>(std::min(i, j)), static_cast<std::uint32_t>(std::max(i, j)));
          }
        }
      }
    });
  }
#pragma omp taskwait
  for (const Found& f : found) {
    if (f.failure) std::rethrow_exception(f.failure);
    for (const auto& [a, b] : f.pairs) keep(a, b);
  }
}

void NeighborList::sort_pairs(std::size_t n) {
  const std::size_t n_pairs = pair_i_.size();
  std::vector<std::uint32_t>& start = sort_start_;
  start.assign(n + 1, 0);
  for (const std::uint32_t i : pair_i_) ++start[i + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t>& by_i = sort_by_i_;
  by_i.resize(n_pairs);
  for (std::size_t k = 0; k < n_pairs; ++k) by_i[start[pair_i_[k]]++] = pair_j_[k];
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t row_begin = k;
    const std::size_t row_end = start[i];  // after the fill: the end of row i
    for (; k < row_end; ++k) {
      const std::uint32_t j = by_i[k];
      std::size_t u = k;
      for (; u > row_begin && pair_j_[u - 1] > j; --u) pair_j_[u] = pair_j_[u - 1];
      pair_j_[u] = j;
      pair_i_[k] = static_cast<std::uint32_t>(i);
    }
  }
}

bool NeighborList::needs_rebuild(std::span<const Vec3> position_m, std::span<const std::uint32_t> movers) const noexcept {
  if (builds_ == 0 || built_at_.size() != position_m.size()) return true;
  DisplacementBound u;
  if (movers.empty()) {
    for (std::size_t i = 0; i < position_m.size(); ++i) u.add(image_(position_m[i] - built_at_[i]), allowance2_[i]);
  } else {
    for (const std::uint32_t i : movers) u.add(image_(position_m[i] - built_at_[i]), allowance2_[i]);
    if (movers.size() < position_m.size()) u.add_at_rest();  // the others did not move
  }
  return must_rebuild(u);
}

std::size_t NeighborList::find(std::size_t i, std::size_t j) const noexcept {
  if (i > j) std::swap(i, j);
  if (i + 1 >= head_.size()) return pair_count();
  const auto begin = pair_j_.begin() + head_[i];
  const auto end = pair_j_.begin() + head_[i + 1];
  const auto it = std::lower_bound(begin, end, static_cast<std::uint32_t>(j));
  if (it == end || *it != j) return pair_count();
  return static_cast<std::size_t>(it - pair_j_.begin());
}

}  // namespace poresift::dem
