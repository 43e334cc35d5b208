#pragma once
// Neighbour search over sphere centres: a uniform grid of cells (a cell list) in a Box with
// per-axis periodicity. Built once from positions and radii, then asked for every pair closer than
// a pair-dependent cutoff, or for every sphere near a point.
//
// Why a hand-written grid rather than a k-d tree such as nanoflann: the job is small (one binning
// pass and a 27-cell scan), a grid needs no dependency in a core that links only the standard
// library, and periodicity is exact and cheap here (a wrapped cell index and a minimum-image
// difference), whereas a tree answers periodic queries only through ghost copies or repeated
// shifted queries. Spheres in a packed bed are close to uniformly dense, the case a grid is best at.
//
// Layout, as HOOMD-blue's neighbour lists: cells are stored flat (compressed sparse rows).
// cell_start()[c] .. cell_start()[c + 1] is the range of cell_particles() holding the indices of
// the spheres in cell c, in increasing index order; cell c = (cx, cy, cz) has the flat index
// cx + nx (cy + ny cz). Copies of positions (wrapped into the box on periodic axes) and radii are
// kept in the same order, so that scanning a cell reads contiguous memory.
//
// The pair rule is d_ij < r_i + r_j + margin_m, with d_ij the minimum-image centre distance. Cells
// are at least 2 r_max + margin_m wide, so every such pair lies in the same or adjacent cells even
// when radii vary by a large factor (polydisperse beds; cells then hold more of the small spheres).
// A periodic axis shorter than three cells is handled by scanning each distinct neighbour cell
// once (one or two cells across), which keeps every pair exactly once.
//
// Grid size: on periodic axes the box, on bounded ones the centres' extent, cut into cells no
// narrower than the largest cutoff. The number of cells is capped at 2N + 64 (by halving the
// axis with the most cells), so that sparse points, a tiny cutoff or a far outlier cost coarser
// cells rather than memory. The list is static: build it again once the spheres have moved.
//
// Minimum image: each pair is reported once, through its nearest image. A periodic axis shorter
// than twice the cutoff can let two spheres touch through two images, or a sphere touch its own
// image; neither is reported.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::bed {

// The minimum image of a difference vector: on each periodic axis of length L, d - L round(d/L).
// Bounded axes are left alone.
Vec3 minimum_image(const Box& box, const Vec3& d) noexcept;

struct NeighbourPair {
  std::size_t i = 0;         // i < j
  std::size_t j = 0;
  Vec3 branch;               // minimum image of c_j - c_i, m
  double dist2 = 0.0;        // |branch|^2, m^2
  double radius_sum_m = 0.0; // r_i + r_j (0 for a list built without radii)
};

struct PointNeighbour {
  std::size_t index = 0;
  Vec3 branch;        // minimum image of c_index - p, m
  double dist2 = 0.0; // |branch|^2, m^2
};

class CellList {
 public:
  // positions: sphere centres (anywhere on periodic axes; they are wrapped). radii: one per
  // position, >= 0, or empty to treat the centres as points (r = 0). margin_m: the pair cutoff's
  // additive part, >= 0. The bounds of bounded axes are taken from the centres, not the box, so
  // that spheres above a free surface or a box left at zero size still bin correctly.
  // Throws std::invalid_argument for non-finite centres or radii, negative radii or margin,
  // radii of the wrong count, or a periodic axis of non-positive length.
  CellList(const Box& box, std::span<const Vec3> positions, std::span<const double> radii, double margin_m);
  CellList(const Bed& bed, double margin_m);

  std::size_t size() const noexcept { return index_.size(); }
  const Box& box() const noexcept { return box_; }
  double margin() const noexcept { return margin_m_; }
  double max_radius() const noexcept { return max_radius_m_; }
  std::array<std::size_t, 3> cells_per_axis() const noexcept { return n_cells_; }
  double cell_width(int axis) const noexcept { return cell_width_m_[static_cast<std::size_t>(axis)]; }
  std::size_t cell_count() const noexcept { return cell_start_.size() - 1; }
  const std::vector<std::size_t>& cell_start() const noexcept { return cell_start_; }
  const std::vector<std::size_t>& cell_particles() const noexcept { return index_; }

  // The minimum image of d in this list's box (as the free function).
  Vec3 minimum_image(const Vec3& d) const noexcept;

  // Every pair i < j with d_ij < r_i + r_j + margin_m, sorted by (i, j).
  std::vector<NeighbourPair> pairs() const;
  // The same pairs in the same order, each turned by make(const NeighbourPair&) into a record of
  // the caller's (default-constructible) type and stored straight into the result: no
  // intermediate list of NeighbourPairs for callers with records of their own (find_contacts).
  template <class Record, class Make>
  std::vector<Record> pairs_as(Make&& make) const;

  // Every sphere that comes within distance_m of the point p: |p - c_i| < r_i + distance_m
  // (minimum image), sorted by index. With radii left empty this is "centres within distance_m".
  // distance_m may exceed a cell or the box; each sphere is still reported once, by its nearest
  // image. The second form reuses out's storage, for callers that query many points; with
  // NeighbourOrder::any it leaves them in the order of the scan (cells, then slots), for callers
  // that sort the results of many queries together anyway (dem::NeighborList).
  enum class NeighbourOrder { by_index, any };
  std::vector<PointNeighbour> within(const Vec3& p, double distance_m) const;
  void within(const Vec3& p, double distance_m, std::vector<PointNeighbour>& out,
              NeighbourOrder order = NeighbourOrder::by_index) const;

 private:
  // The pairs in two passes, both in cell order so that they read memory in order. Pass 1
  // (group_pairs) finds, for the sphere in each slot (place in cell order) a, the slots of its
  // partners j > i = index_[a], sorted by j, and appends them to `slots`; offset[i] (after a
  // prefix sum over i) is where sphere i's pairs go in the (i, j)-sorted result. Pass 2
  // (pairs_as) rereads the groups in the same order and writes each into its place. Only one
  // slot per pair is held in between, not a whole record, and no global sort is needed.
  struct PairGroups {
    std::vector<std::size_t> slots;
    std::vector<std::size_t> offset;  // size() + 1 entries
  };
  PairGroups group_pairs() const;

  std::size_t cell_of(const Vec3& wrapped) const noexcept;
  Vec3 wrap(const Vec3& p) const noexcept;
  // The minimum image of to - from, for points wrapped into the box on periodic axes: there
  // |d| < L, so one conditional shift by L suffices.
  Vec3 difference(const Vec3& from, const Vec3& to) const noexcept {
    Vec3 d = to - from;
    for (int axis = 0; axis < 3; ++axis) {
      const auto a = static_cast<std::size_t>(axis);
      if (!box_.periodic[a]) continue;
      double& c = coordinate(d, axis);
      if (c > half_length_m_[a]) {
        c -= length_m_[a];
      } else if (c < -half_length_m_[a]) {
        c += length_m_[a];
      }
    }
    return d;
  }

  Box box_;
  double margin_m_ = 0.0;
  double max_radius_m_ = 0.0;
  std::array<double, 3> origin_m_{};      // lower corner of the grid
  std::array<double, 3> length_m_{};      // box length on periodic axes, centre extent on bounded
  std::array<double, 3> half_length_m_{}; // length_m_ / 2 on periodic axes
  std::array<double, 3> cell_width_m_{};
  std::array<double, 3> inv_cell_width_{};  // 1/m; 0 where the axis has no extent
  std::array<std::size_t, 3> n_cells_{1, 1, 1};
  std::vector<std::size_t> cell_start_;   // CSR offsets, cell_count() + 1 entries
  std::vector<std::size_t> index_;        // sphere indices, grouped by cell
  std::vector<Vec3> sorted_position_;     // wrapped centres, in index_ order
  std::vector<double> sorted_radius_;     // radii, in index_ order
};

template <class Record, class Make>
std::vector<Record> CellList::pairs_as(Make&& make) const {
  const PairGroups groups = group_pairs();
  std::vector<Record> out(groups.slots.size());
  std::size_t k = 0;
  for (std::size_t a = 0; a < size(); ++a) {
    const std::size_t i = index_[a];
    const Vec3 pi = sorted_position_[a];
    const double ri = sorted_radius_[a];
    const std::size_t first = groups.offset[i];
    const std::size_t last = groups.offset[i + 1];
    for (std::size_t o = first; o < last; ++o, ++k) {
      const std::size_t b = groups.slots[k];
      const Vec3 d = difference(pi, sorted_position_[b]);  // as pass 1 computed it, bit for bit
      out[o] = make(NeighbourPair{i, index_[b], d, norm2(d), ri + sorted_radius_[b]});
    }
  }
  return out;
}

}  // namespace poresift::bed
