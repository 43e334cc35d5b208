#include "poresift/bed/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace poresift::bed {

namespace {

// Cells are made this much wider than the largest cutoff, so that rounding in the cell index
// ((c - origin) / w) can never put two spheres closer than the cutoff two cells apart.
constexpr double kCellSlack = 1e-9;
// At most this many cells per sphere (plus a constant): bounds memory when the cutoff is tiny
// next to the extent (sparse points, or radii and margin all zero). Coarser cells stay correct.
constexpr double kMaxCellsPerSphere = 2.0;
constexpr double kMaxCellsPerAxis = 1 << 20;

double& at(std::array<double, 3>& a, int axis) noexcept { return a[static_cast<std::size_t>(axis)]; }
double at(const std::array<double, 3>& a, int axis) noexcept { return a[static_cast<std::size_t>(axis)]; }

// Distinct cell coordinates along one axis, at most three and in increasing order, for the cells
// adjacent to k (k - 1, k, k + 1): wrapped on a periodic axis, clipped on a bounded one. On a
// periodic axis of one or two cells the wrapped coordinates repeat; each is kept once, so that no
// pair is seen twice from the same cell.
struct AxisCells {
  std::array<std::size_t, 3> k{};
  std::size_t count = 0;
};

AxisCells adjacent_cells(std::size_t k, std::size_t n, bool periodic) noexcept {
  AxisCells out;
  if (n == 1) {
    out.k[0] = 0;
    out.count = 1;
  } else if (periodic && n == 2) {
    out.k = {0, 1, 0};
    out.count = 2;
  } else if (periodic) {
    // Listed in increasing order, so that consecutive ones form runs in storage.
    if (k == 0) {
      out.k = {0, 1, n - 1};
    } else if (k + 1 == n) {
      out.k = {0, n - 2, n - 1};
    } else {
      out.k = {k - 1, k, k + 1};
    }
    out.count = 3;
  } else {
    const std::size_t lo = k == 0 ? 0 : k - 1;
    const std::size_t hi = std::min(k + 1, n - 1);
    for (std::size_t c = lo; c <= hi; ++c) out.k[out.count++] = c;
  }
  return out;
}

// A range [begin, end) of slots in the cell-ordered arrays.
struct SlotRange {
  std::size_t begin = 0;
  std::size_t end = 0;
};

}  // namespace

Vec3 minimum_image(const Box& box, const Vec3& d) noexcept {
  Vec3 out = d;
  for (int axis = 0; axis < 3; ++axis) {
    if (!box.periodic[static_cast<std::size_t>(axis)]) continue;
    const double len = box.length(axis);
    double& c = coordinate(out, axis);
    c -= len * std::nearbyint(c / len);
  }
  return out;
}

CellList::CellList(const Bed& bed, double margin_m) : CellList(bed.box, bed.position, bed.radius, margin_m) {}

CellList::CellList(const Box& box, std::span<const Vec3> positions, std::span<const double> radii, double margin_m)
    : box_(box), margin_m_(margin_m) {
  const std::size_t n = positions.size();
  if (!radii.empty() && radii.size() != n) {
    throw std::invalid_argument("CellList: " + std::to_string(radii.size()) + " radii for " + std::to_string(n) +
                                " positions");
  }
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) {
    throw std::invalid_argument("CellList: margin_m must be finite and >= 0");
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (box.periodic[static_cast<std::size_t>(axis)] && !(box.length(axis) > 0.0 && std::isfinite(box.length(axis)))) {
      throw std::invalid_argument("CellList: periodic axis " + std::to_string(axis) + " has non-positive length");
    }
  }
  for (std::size_t s = 0; s < n; ++s) {
    const Vec3& p = positions[s];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw std::invalid_argument("CellList: centre " + std::to_string(s) + " is not finite");
    }
    if (!radii.empty()) {
      if (!(radii[s] >= 0.0) || !std::isfinite(radii[s])) {
        throw std::invalid_argument("CellList: radius " + std::to_string(s) + " is negative or not finite");
      }
      max_radius_m_ = std::max(max_radius_m_, radii[s]);
    }
  }

  // The grid's extent: the box on periodic axes, the centres' bounding interval on bounded ones.
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    if (box.periodic[a]) {
      origin_m_[a] = coordinate(box.lo, axis);
      length_m_[a] = box.length(axis);
      half_length_m_[a] = 0.5 * length_m_[a];
    } else if (n > 0) {
      double lo = coordinate(positions[0], axis);
      double hi = lo;
      for (const auto& p : positions) {
        lo = std::min(lo, coordinate(p, axis));
        hi = std::max(hi, coordinate(p, axis));
      }
      origin_m_[a] = lo;
      length_m_[a] = hi - lo;
    }
  }

  // Cell width >= the largest pair cutoff 2 r_max + margin, so that a pair within cutoff lies in
  // the same or adjacent cells on every axis: n = floor(L / cutoff) cells of width L / n.
  const double width_target_m = (2.0 * max_radius_m_ + margin_m_) * (1.0 + kCellSlack);
  std::array<double, 3> cells{1.0, 1.0, 1.0};
  for (int axis = 0; axis < 3; ++axis) {
    const double len = at(length_m_, axis);
    if (len <= 0.0) continue;
    const double want = width_target_m > 0.0 ? std::floor(len / width_target_m) : kMaxCellsPerAxis;
    at(cells, axis) = std::clamp(want, 1.0, kMaxCellsPerAxis);
  }
  const double cap = kMaxCellsPerSphere * static_cast<double>(n) + 64.0;
  while (cells[0] * cells[1] * cells[2] > cap) {
    // Halve the axis with the most cells: a far outlier on a bounded axis then coarsens that axis
    // alone instead of every axis, keeping the others fine.
    double& most = *std::max_element(cells.begin(), cells.end());
    most = std::max(1.0, std::floor(0.5 * most));
  }
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    n_cells_[a] = static_cast<std::size_t>(cells[a]);
    if (length_m_[a] > 0.0) {
      cell_width_m_[a] = length_m_[a] / cells[a];
      inv_cell_width_[a] = cells[a] / length_m_[a];
    }
  }

  // Counting sort into cells. Filling in index order leaves each cell's indices increasing.
  const std::size_t n_total = n_cells_[0] * n_cells_[1] * n_cells_[2];
  std::vector<std::size_t> cell_of_sphere(n);
  cell_start_.assign(n_total + 1, 0);
  for (std::size_t s = 0; s < n; ++s) {
    cell_of_sphere[s] = cell_of(wrap(positions[s]));
    ++cell_start_[cell_of_sphere[s] + 1];
  }
  for (std::size_t c = 0; c < n_total; ++c) cell_start_[c + 1] += cell_start_[c];
  index_.resize(n);
  sorted_position_.resize(n);
  sorted_radius_.assign(n, 0.0);
  std::vector<std::size_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t slot = fill[cell_of_sphere[s]]++;
    index_[slot] = s;
    sorted_position_[slot] = wrap(positions[s]);  // recomputed: cheaper than a stored copy
    if (!radii.empty()) sorted_radius_[slot] = radii[s];
  }
}

Vec3 CellList::wrap(const Vec3& p) const noexcept {
  Vec3 out = p;
  for (int axis = 0; axis < 3; ++axis) {
    if (!box_.periodic[static_cast<std::size_t>(axis)]) continue;
    const double lo = at(origin_m_, axis);
    const double len = at(length_m_, axis);
    double& c = coordinate(out, axis);
    c -= len * std::floor((c - lo) / len);
    if (c >= lo + len) c -= len;  // rounding can land exactly on hi
    if (c < lo) c = lo;
  }
  return out;
}

std::size_t CellList::cell_of(const Vec3& wrapped) const noexcept {
  std::array<std::size_t, 3> k{};
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    const double t = (coordinate(wrapped, axis) - origin_m_[a]) * inv_cell_width_[a];
    const auto last = static_cast<double>(n_cells_[a] - 1);
    k[a] = t <= 0.0 ? 0 : static_cast<std::size_t>(std::min(std::floor(t), last));
  }
  return k[0] + n_cells_[0] * (k[1] + n_cells_[1] * k[2]);
}

Vec3 CellList::minimum_image(const Vec3& d) const noexcept { return bed::minimum_image(box_, d); }

CellList::PairGroups CellList::group_pairs() const {
  const std::size_t n = size();
  const auto [nx, ny, nz] = n_cells_;
  PairGroups groups;
  groups.slots.reserve(3 * n);  // a dense monodisperse bed has about 3 partners j > i per sphere
  groups.offset.assign(n + 1, 0);
  std::vector<std::size_t>& slots = groups.slots;
  std::array<SlotRange, 18> ranges{};  // 3 x 3 (y, z) neighbours x at most 2 runs along x

  for (std::size_t cz = 0; cz < nz; ++cz) {
    const AxisCells zs = adjacent_cells(cz, nz, box_.periodic[2]);
    for (std::size_t cy = 0; cy < ny; ++cy) {
      const AxisCells ys = adjacent_cells(cy, ny, box_.periodic[1]);
      for (std::size_t cx = 0; cx < nx; ++cx) {
        const std::size_t cell = cx + nx * (cy + ny * cz);
        if (cell_start_[cell] == cell_start_[cell + 1]) continue;
        // The adjacent cells as runs of consecutive x, which are consecutive in CSR storage.
        const AxisCells xs = adjacent_cells(cx, nx, box_.periodic[0]);
        std::size_t n_ranges = 0;
        for (std::size_t iz = 0; iz < zs.count; ++iz) {
          for (std::size_t iy = 0; iy < ys.count; ++iy) {
            const std::size_t row = nx * (ys.k[iy] + ny * zs.k[iz]);
            std::size_t run_lo = xs.k[0];
            for (std::size_t ix = 1; ix <= xs.count; ++ix) {
              if (ix < xs.count && xs.k[ix] == xs.k[ix - 1] + 1) continue;
              ranges[n_ranges++] = {cell_start_[row + run_lo], cell_start_[row + xs.k[ix - 1] + 1]};
              if (ix < xs.count) run_lo = xs.k[ix];
            }
          }
        }

        for (std::size_t a = cell_start_[cell]; a < cell_start_[cell + 1]; ++a) {
          const std::size_t i = index_[a];
          const Vec3 pi = sorted_position_[a];
          const double ri = sorted_radius_[a];
          const std::size_t first = slots.size();
          std::size_t candidates = 0;
          for (std::size_t r = 0; r < n_ranges; ++r) candidates += ranges[r].end - ranges[r].begin;
          slots.resize(first + candidates);
          std::size_t* out = slots.data() + first;
          std::size_t kept = 0;
          // Both tests fail unpredictably (half the candidates have the lower index, a few in
          // ten are within the cutoff): every candidate is written and kept only if it passes,
          // without a branch (a quarter off the DEM's rebuilds of a settling bed).
          for (std::size_t r = 0; r < n_ranges; ++r) {
            for (std::size_t b = ranges[r].begin; b < ranges[r].end; ++b) {
              const Vec3 d = difference(pi, sorted_position_[b]);
              const double cutoff_m = ri + sorted_radius_[b] + margin_m_;  // (r_i + r_j) + margin, as documented
              out[kept] = b;
              // Each unordered pair once, from its lower index.
              kept += static_cast<std::size_t>(index_[b] > i) & static_cast<std::size_t>(norm2(d) < cutoff_m * cutoff_m);
            }
          }
          slots.resize(first + kept);
          // Groups are short (a few to a few tens of pairs): insertion sort by j.
          for (std::size_t u = first + 1; u < slots.size(); ++u) {
            const std::size_t key = slots[u];
            const std::size_t key_j = index_[key];
            std::size_t v = u;
            for (; v > first && index_[slots[v - 1]] > key_j; --v) slots[v] = slots[v - 1];
            slots[v] = key;
          }
          groups.offset[i + 1] = slots.size() - first;
        }
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) groups.offset[i + 1] += groups.offset[i];
  return groups;
}

std::vector<NeighbourPair> CellList::pairs() const {
  return pairs_as<NeighbourPair>([](const NeighbourPair& p) { return p; });
}

std::vector<PointNeighbour> CellList::within(const Vec3& p, double distance_m) const {
  std::vector<PointNeighbour> out;
  within(p, distance_m, out);
  return out;
}

void CellList::within(const Vec3& p, double distance_m, std::vector<PointNeighbour>& out, NeighbourOrder order) const {
  out.clear();
  const double reach_m = max_radius_m_ + distance_m;  // no centre farther than this can qualify
  if (size() == 0 || !(reach_m > 0.0) || !std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
    return;
  }
  const Vec3 q = wrap(p);
  // Cells overlapped by [q - reach, q + reach] on each axis, a little wider so that rounding in
  // q +- reach cannot drop a boundary cell. On a periodic axis the range wraps and, when it
  // spans the whole axis, is every cell once; on a bounded axis it is clipped to the grid.
  const double scan_m = reach_m * (1.0 + kCellSlack);
  std::array<std::size_t, 3> first{};
  std::array<std::size_t, 3> count{};
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    const std::size_t cells = n_cells_[a];
    const double c = coordinate(q, axis) - origin_m_[a];
    const double inv = inv_cell_width_[a];
    const double lo = std::floor((c - scan_m) * inv);
    const double hi = std::floor((c + scan_m) * inv);
    if (box_.periodic[a]) {
      if (cells == 1 || !(hi - lo + 1.0 < static_cast<double>(cells))) {
        first[a] = 0;
        count[a] = cells;
      } else {
        const auto m = static_cast<double>(cells);
        first[a] = static_cast<std::size_t>(lo - m * std::floor(lo / m));
        count[a] = static_cast<std::size_t>(hi - lo) + 1;
      }
    } else {
      const double last = static_cast<double>(cells - 1);
      const double clo = std::clamp(lo, 0.0, last);
      const double chi = std::clamp(hi, 0.0, last);
      first[a] = static_cast<std::size_t>(clo);
      count[a] = static_cast<std::size_t>(chi - clo) + 1;
    }
  }

  const auto [nx, ny, nz] = n_cells_;
  // first < n and count <= n on each axis, so a wrapped coordinate needs one subtraction at most
  // (an integer division per cell was a tenth of a DEM rebuild's time).
  const auto wrapped = [](std::size_t k, std::size_t n) { return k >= n ? k - n : k; };
  for (std::size_t iz = 0; iz < count[2]; ++iz) {
    const std::size_t kz = wrapped(first[2] + iz, nz);
    for (std::size_t iy = 0; iy < count[1]; ++iy) {
      const std::size_t ky = wrapped(first[1] + iy, ny);
      for (std::size_t ix = 0; ix < count[0]; ++ix) {
        const std::size_t kx = wrapped(first[0] + ix, nx);
        const std::size_t cell = kx + nx * (ky + ny * kz);
        for (std::size_t b = cell_start_[cell]; b < cell_start_[cell + 1]; ++b) {
          const double limit_m = sorted_radius_[b] + distance_m;
          if (limit_m <= 0.0) continue;
          const Vec3 d = difference(q, sorted_position_[b]);
          const double dist2 = norm2(d);
          if (dist2 < limit_m * limit_m) out.push_back({index_[b], d, dist2});
        }
      }
    }
  }
  if (order == NeighbourOrder::by_index)
    std::sort(out.begin(), out.end(), [](const PointNeighbour& x, const PointNeighbour& y) { return x.index < y.index; });
}

}  // namespace poresift::bed
