#include "poresift/throats/tessellation.hpp"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#ifdef CGAL_LINKED_WITH_TBB
#include <CGAL/Spatial_lock_grid_3.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>
#endif

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace poresift::throats {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

using RegularVb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K, CGAL::Regular_triangulation_vertex_base_3<K>>;
// A cell's info: whether its (ortho)sphere was checked and is certain (cell_is_certain), and
// whether the pass over the cells in build() has reached it. A struct, so that new cells start
// at 0 (an integer info would be left uninitialised).
struct CellCheck {
  // window: uncertain because of the spheres a slab did not see (not of the periodic images).
  static constexpr std::uint8_t checked = 1, certain = 2, visited = 4, window = 8;
  std::uint8_t state = 0;
};

using RegularCb = CGAL::Triangulation_cell_base_with_info_3<CellCheck, K, CGAL::Regular_triangulation_cell_base_3<K>>;
template <class Tag>
using RegularTds = CGAL::Triangulation_data_structure_3<RegularVb, RegularCb, Tag>;
using Regular = CGAL::Regular_triangulation_3<K, RegularTds<CGAL::Sequential_tag>>;

using DelaunayVb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
using DelaunayCb = CGAL::Triangulation_cell_base_with_info_3<CellCheck, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;
template <class Tag>
using DelaunayTds = CGAL::Triangulation_data_structure_3<DelaunayVb, DelaunayCb, Tag>;
using Delaunay = CGAL::Delaunay_triangulation_3<K, DelaunayTds<CGAL::Sequential_tag>>;

#ifdef CGAL_LINKED_WITH_TBB
// CGAL's parallel insertion: threads lock the cells they change through a grid over the points'
// bounding box. The result is the same triangulation as the sequential one; only its storage
// order differs, which the canonical facet order below removes.
using Lock = CGAL::Spatial_lock_grid_3<CGAL::Tag_priority_blocking>;
using RegularParallel = CGAL::Regular_triangulation_3<K, RegularTds<CGAL::Parallel_tag>, Lock>;
using DelaunayParallel = CGAL::Delaunay_triangulation_3<K, DelaunayTds<CGAL::Parallel_tag>, CGAL::Default, Lock>;
#endif

constexpr double kInf = std::numeric_limits<double>::infinity();

// A site's place in the (sphere, image) order: image offsets packed so that image (0, 0, 0)
// compares as 0 within the same sphere... any total order works as long as it is translation
// invariant on the images of one facet: comparing the image offsets lexicographically is.
struct SiteKey {
  std::uint32_t sphere;
  std::array<std::int16_t, 3> image;
  friend bool operator<(const SiteKey& a, const SiteKey& b) {
    if (a.sphere != b.sphere) return a.sphere < b.sphere;
    return a.image < b.image;
  }
  bool original() const { return image[0] == 0 && image[1] == 0 && image[2] == 0; }
};

struct Sites {
  std::vector<Sphere> sphere;
  std::vector<std::uint32_t> source;
  std::vector<SiteKey> key;
};

// The spheres (and their periodic images within the margin) whose centres lie in [win_lo, win_hi]
// in z: a slab with its margin, or (+-inf) the whole bed.
Sites make_sites(const bed::Bed& bed, double margin, double win_lo, double win_hi) {
  Sites s;
  std::array<int, 3> reach{0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    if (bed.box.periodic[a]) reach[a] = static_cast<int>(std::ceil(margin / bed.box.length(a)));
    // The canonical order packs image offsets into 8 bits each (facet_code).
    if (reach[a] > 127) throw std::runtime_error("the periodic image margin did not converge: the bed is too sparse for a tessellation");
  }
  const std::size_t n = bed.size();
  s.sphere.reserve(n + n / 4);
  for (std::size_t i = 0; i < n; ++i) {
    if (bed.position[i].z < win_lo || bed.position[i].z > win_hi) continue;
    for (int ix = -reach[0]; ix <= reach[0]; ++ix) {
      for (int iy = -reach[1]; iy <= reach[1]; ++iy) {
        for (int iz = -reach[2]; iz <= reach[2]; ++iz) {
          const std::array<int, 3> img{ix, iy, iz};
          Vec3 p = bed.position[i];
          bool keep = true;
          for (int a = 0; a < 3 && keep; ++a) {
            if (img[a] == 0) continue;
            double& c = bed::coordinate(p, a);
            c += img[a] * bed.box.length(a);
            keep = c >= bed::coordinate(bed.box.lo, a) - margin && c < bed::coordinate(bed.box.hi, a) + margin;
          }
          if (!keep) continue;
          s.sphere.push_back({p, bed.radius[i]});
          s.source.push_back(static_cast<std::uint32_t>(i));
          s.key.push_back({static_cast<std::uint32_t>(i),
                           {static_cast<std::int16_t>(ix), static_cast<std::int16_t>(iy), static_cast<std::int16_t>(iz)}});
        }
      }
    }
  }
  if (s.sphere.size() >= std::numeric_limits<std::uint32_t>::max()) {
    throw std::runtime_error("too many spheres for the tessellation (more than 4e9 with images)");
  }
  return s;
}

// What one triangulation keeps and what it must check.
struct Region {
  double own_lo = -kInf, own_hi = kInf;  // a facet's, cell's or sphere's first vertex z
  double z_lo = -kInf, z_hi = kInf;      // facets analysed: centroid z in [z_lo, z_hi]
  double win_lo = -kInf, win_hi = kInf;  // z of the sites this triangulation saw
  Vec3 bed_lo, bed_hi;  // extent of the bed's centres (the bounded axes' share of the sites)
  bool owns(double z) const { return z >= own_lo && z < own_hi; }
  bool analysed(double z) const { return z >= z_lo && z <= z_hi; }
};

// The (ortho)sphere of a cell, and whether the point set could hold a conflicting point outside
// the copied region. A weighted point (q, w) conflicts when |o - q|^2 - w < R^2, so only points
// within sqrt(R^2 + w_max) of o matter; on bounded axes they also lie within the bed's extent,
// which cuts the huge, flat balls of the cells under a free surface or above a floor down to
// their small part that reaches the spheres. That part must stay inside the copied region on
// every periodic axis, and, for a slab, inside the z range of the sites it saw (wherever that
// range leaves out spheres of the bed).
enum class Certainty : std::uint8_t { certain, images, window };

template <class Tr>
Certainty cell_is_certain(const Tr& tr, typename Tr::Cell_handle c, const bed::Box& box, double margin, double r_max,
                     const Region& region) {
  const auto o = tr.dual(c);
  const auto& p0 = c->vertex(0)->point();
  double r2;
  if constexpr (requires { p0.weight(); }) {
    r2 = CGAL::squared_distance(o, p0.point()) - p0.weight();
  } else {
    r2 = CGAL::squared_distance(o, p0);
  }
  const double oc[3] = {o.x(), o.y(), o.z()};
  const double full2 = std::max(r2, 0.0) + r_max * r_max;
  double reach2 = full2;
  for (int a = 0; a < 3; ++a) {
    if (box.periodic[a]) continue;
    const double below = bed::coordinate(region.bed_lo, a) - oc[a];
    const double above = oc[a] - bed::coordinate(region.bed_hi, a);
    const double outside = std::max({below, above, 0.0});
    reach2 -= outside * outside;
  }
  if (reach2 <= 0.0) return Certainty::certain;  // the ball misses every site
  const double reach = std::sqrt(reach2);
  for (int a = 0; a < 3; ++a) {
    if (!box.periodic[a]) continue;
    if (oc[a] - reach < bed::coordinate(box.lo, a) - margin || oc[a] + reach > bed::coordinate(box.hi, a) + margin) {
      return Certainty::images;
    }
  }
  // The spheres a slab did not see: centres in [bed_lo.z, win_lo) and (win_hi, bed_hi.z], and
  // within the bed's extent on the other bounded axes.
  double across2 = 0.0;
  for (int a = 0; a < 2; ++a) {
    if (box.periodic[a]) continue;
    const double outside = std::max({bed::coordinate(region.bed_lo, a) - oc[a], oc[a] - bed::coordinate(region.bed_hi, a), 0.0});
    across2 += outside * outside;
  }
  auto reaches = [&](double z0, double z1) {
    const double dz = std::max({z0 - oc[2], oc[2] - z1, 0.0});
    return across2 + dz * dz < full2;
  };
  if (region.win_lo > region.bed_lo.z && reaches(region.bed_lo.z, region.win_lo)) return Certainty::window;
  if (region.win_hi < region.bed_hi.z && reaches(region.win_hi, region.bed_hi.z)) return Certainty::window;
  return Certainty::certain;
}

enum class Built : std::uint8_t { ok, margin_too_small, window_too_small };

template <class Tr>
Tr triangulate(const Sites& sites, int threads) {
  std::vector<std::pair<typename Tr::Point, std::uint32_t>> points;
  points.reserve(sites.sphere.size());
  for (std::uint32_t i = 0; i < sites.sphere.size(); ++i) {
    const Sphere& sp = sites.sphere[i];
    const K::Point_3 p(sp.center.x, sp.center.y, sp.center.z);
    if constexpr (std::is_same_v<typename Tr::Point, K::Weighted_point_3>) {
      points.emplace_back(K::Weighted_point_3(p, sp.radius * sp.radius), i);
    } else {
      points.emplace_back(p, i);
    }
  }
#ifdef CGAL_LINKED_WITH_TBB
  if constexpr (std::is_same_v<typename Tr::Concurrency_tag, CGAL::Parallel_tag>) {
    CGAL::Bbox_3 box;
    for (const auto& sp : sites.sphere) box += CGAL::Bbox_3(sp.center.x, sp.center.y, sp.center.z, sp.center.x, sp.center.y, sp.center.z);
    Lock lock(box, 50);
    tbb::task_arena arena(threads);
    std::optional<Tr> tr;
    arena.execute([&] { tr.emplace(points.begin(), points.end(), &lock); });
    tr->set_lock_data_structure(nullptr);  // the lock dies here; the triangulation is not changed again
    return std::move(*tr);
  }
#endif
  (void)threads;
  return Tr(points.begin(), points.end());
}

template <class Tr>
Built build(const bed::Bed& bed, const Sites& sites, double margin, const Region& region, Tessellated& out, int threads) {
  Tr tr = triangulate<Tr>(sites, threads);
  const double r_max = bed.max_radius();

  out.facets.clear();
  out.hull_facets = 0;
  out.cells = 0;
  out.cell_volume_m3 = 0.0;
  out.cell_sides = 0;

  // One pass over the cells. Each facet is seen from the first of its two cells to come (a cell
  // is marked when its turn comes, and a neighbour already marked has taken the facet they
  // share), a hull facet from its finite cell. A cell's certainty is computed once, however many
  // of its facets ask.
  auto certain = [&](typename Tr::Cell_handle c) {
    std::uint8_t& state = c->info().state;
    if (!(state & CellCheck::checked)) {
      state |= CellCheck::checked;
      const Certainty k = cell_is_certain(tr, c, bed.box, margin, r_max, region);
      if (k == Certainty::certain) state |= CellCheck::certain;
      if (k == Certainty::window) state |= CellCheck::window;
    }
    return (state & CellCheck::certain) != 0;
  };
  // Which margin to grow for an uncertain cell.
  auto too_small = [](typename Tr::Cell_handle c) {
    return (c->info().state & CellCheck::window) ? Built::window_too_small : Built::margin_too_small;
  };
  auto z_of = [&](std::uint32_t site) { return sites.sphere[site].center.z; };
  auto by_key = [&](std::uint32_t a, std::uint32_t b) { return sites.key[a] < sites.key[b]; };
  // About two kept interior facets per kept cell, and the bed's share of the cells is kept.
  out.facets.reserve(static_cast<std::size_t>(2.1 * static_cast<double>(tr.number_of_cells()) *
                                              static_cast<double>(bed.size()) / static_cast<double>(sites.sphere.size())));
  // Completeness: a facet is listed from its first vertex's star, and a star whose cells are
  // all certain is the whole bed's star (each certain cell is a cell of the whole bed, and the
  // cells around a vertex close up). So the stars of the owned originals in the analysed range
  // are checked as the pass goes, and after it those of the first vertices of analysed facets
  // that lie outside the range (a facet's centroid is in the range, a vertex may be below or
  // above it). Not every vertex near the range: under a free surface and above a floor the hull's
  // flat cells have huge orthospheres that no margin makes certain.
  std::vector<char> star_listed(sites.sphere.size(), 0);
  std::vector<typename Tr::Vertex_handle> stars_left;
  for (auto c = tr.finite_cells_begin(); c != tr.finite_cells_end(); ++c) {
    c->info().state |= CellCheck::visited;
    const std::array<typename Tr::Vertex_handle, 4> vh{c->vertex(0), c->vertex(1), c->vertex(2), c->vertex(3)};
    const std::array<std::uint32_t, 4> v{vh[0]->info(), vh[1]->info(), vh[2]->info(), vh[3]->info()};
    for (std::uint32_t site : v) {
      const double z = z_of(site);
      if (sites.key[site].original() && region.owns(z) && region.analysed(z) && !certain(c)) return too_small(c);
    }
    const std::uint32_t first = *std::min_element(v.begin(), v.end(), by_key);
    if (sites.key[first].original() && region.owns(z_of(first))) {
      ++out.cells;
      out.cell_volume_m3 += tr.tetrahedron(c).volume();
      for (int i = 0; i < 4; ++i) {
        if (!tr.is_infinite(c->neighbor(i))) ++out.cell_sides;
      }
    }
    for (int i = 0; i < 4; ++i) {
      const auto n = c->neighbor(i);
      if (n->info().state & CellCheck::visited) continue;
      std::array<int, 3> local{(i + 1) & 3, (i + 2) & 3, (i + 3) & 3};
      std::sort(local.begin(), local.end(), [&](int a, int b) { return by_key(v[a], v[b]); });
      const std::array<std::uint32_t, 3> f{v[local[0]], v[local[1]], v[local[2]]};
      if (!sites.key[f[0]].original() || !region.owns(z_of(f[0]))) continue;
      if (tr.is_infinite(n)) {
        ++out.hull_facets;
        continue;
      }
      // The centroid as analyze_throats computes it, from the sites in canonical order.
      const double zc = (z_of(f[0]) + z_of(f[1]) + z_of(f[2])) / 3.0;
      if (region.analysed(zc)) {
        if (!certain(c)) return too_small(c);
        if (!certain(n)) return too_small(n);
        if (!region.analysed(z_of(f[0])) && !star_listed[f[0]]) {
          star_listed[f[0]] = 1;
          stars_left.push_back(vh[local[0]]);
        }
      }
      std::array<std::uint32_t, 2> apex{v[i], n->vertex(n->index(c))->info()};
      if (by_key(apex[1], apex[0])) std::swap(apex[0], apex[1]);
      out.facets.push_back({f, apex});
    }
  }
  std::vector<typename Tr::Cell_handle> star;
  for (const auto& vh : stars_left) {
    star.clear();
    tr.finite_incident_cells(vh, std::back_inserter(star));
    for (const auto& c : star) {
      if (!certain(c)) return too_small(c);
    }
  }

  std::vector<char> present(bed.size(), 0);
  for (auto v = tr.finite_vertices_begin(); v != tr.finite_vertices_end(); ++v) present[sites.source[v->info()]] = 1;
  out.hidden_spheres = 0;
  for (std::size_t i = 0; i < bed.size(); ++i) out.hidden_spheres += (!present[i] && region.owns(bed.position[i].z)) ? 1 : 0;
  return Built::ok;
}

// The canonical order: by the facets' sites in (sphere, image) order. A counting sort on the
// first vertex's sphere (the first vertex is an original, so its sphere says all), then the few
// facets of each sphere by their other two sites: linear in the facets, where a comparison sort
// of the whole list cost as much as the constrictions.
void sort_facets(std::vector<TessellationFacet>& facets, const Sites& sites, std::size_t n_spheres) {
  std::vector<std::uint32_t> start(n_spheres + 1, 0);
  for (const auto& f : facets) ++start[sites.source[f.site[0]] + 1];
  for (std::size_t i = 0; i < n_spheres; ++i) start[i + 1] += start[i];
  std::vector<TessellationFacet> sorted(facets.size());
  {
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (const auto& f : facets) sorted[next[sites.source[f.site[0]]]++] = f;
  }
  facets.clear();
  facets.shrink_to_fit();
  auto later_sites = [&](const TessellationFacet& a, const TessellationFacet& b) {
    const SiteKey& a1 = sites.key[a.site[1]];
    const SiteKey& b1 = sites.key[b.site[1]];
    if (a1 < b1) return true;
    if (b1 < a1) return false;
    return sites.key[a.site[2]] < sites.key[b.site[2]];
  };
  for (std::size_t i = 0; i < n_spheres; ++i) {
    if (start[i + 1] - start[i] > 1) std::sort(sorted.begin() + start[i], sorted.begin() + start[i + 1], later_sites);
  }
  facets = std::move(sorted);
}

int resolved_threads(int threads) {
#ifdef CGAL_LINKED_WITH_TBB
  return threads > 0 ? threads : tbb::info::default_concurrency();
#else
  (void)threads;
  return 1;
#endif
}

template <class Tr, class TrParallel>
Built build_any(const bed::Bed& bed, const Sites& sites, double margin, const Region& region, Tessellated& out, int threads) {
  if constexpr (!std::is_same_v<Tr, TrParallel>) {
    if (threads > 1 && sites.sphere.size() >= kParallelMinSites) return build<TrParallel>(bed, sites, margin, region, out, threads);
  }
  return build<Tr>(bed, sites, margin, region, out, 1);
}

// The margin grows until the check passes; with `windowed`, the sites seen are those within it
// of the owned range in z, [own_lo - margin, own_hi + margin].
Tessellated tessellate_region(const bed::Bed& bed, Tessellation kind, Region region, bool windowed,
                              const TessellationOptions& options) {
  if (bed.size() < 4) throw std::runtime_error("a tessellation needs at least 4 spheres");
  double margin = options.initial_margin_m > 0.0 ? options.initial_margin_m : 5.0 * bed.max_radius();
  double window_margin = options.initial_slab_margin_m > 0.0 ? options.initial_slab_margin_m : margin;
  region.bed_lo = region.bed_hi = bed.position.front();
  for (const Vec3& p : bed.position) {
    region.bed_lo = {std::min(region.bed_lo.x, p.x), std::min(region.bed_lo.y, p.y), std::min(region.bed_lo.z, p.z)};
    region.bed_hi = {std::max(region.bed_hi.x, p.x), std::max(region.bed_hi.y, p.y), std::max(region.bed_hi.z, p.z)};
  }
  const int threads = resolved_threads(options.threads);
#ifdef CGAL_LINKED_WITH_TBB
  using RegularP = RegularParallel;
  using DelaunayP = DelaunayParallel;
#else
  using RegularP = Regular;
  using DelaunayP = Delaunay;
#endif
  Tessellated out;
  for (int attempt = 0; attempt < 8; ++attempt) {
    if (windowed) {
      region.win_lo = region.own_lo - window_margin;
      region.win_hi = region.own_hi + window_margin;
    }
    Sites sites = make_sites(bed, margin, region.win_lo, region.win_hi);
    if (sites.sphere.size() < 4) {
      // A slab with too few spheres in reach: nothing of it can be analysed, and nothing is owned.
      if (region.win_lo <= region.bed_lo.z && region.win_hi >= region.bed_hi.z) {
        throw std::runtime_error("a tessellation needs at least 4 spheres");
      }
      window_margin *= 2.0;
      continue;
    }
    const Built built = kind == Tessellation::weighted_delaunay
                            ? build_any<Regular, RegularP>(bed, sites, margin, region, out, threads)
                            : build_any<Delaunay, DelaunayP>(bed, sites, margin, region, out, threads);
    if (built == Built::ok) {
      sort_facets(out.facets, sites, bed.size());
      out.site = std::move(sites.sphere);
      out.site_sphere = std::move(sites.source);
      out.site_image.resize(sites.key.size());
      for (std::size_t i = 0; i < sites.key.size(); ++i) out.site_image[i] = sites.key[i].image;
      out.own_z_lo = region.own_lo;
      out.own_z_hi = region.own_hi;
      out.ghost_margin_m = margin;
      out.slab_margin_m = windowed ? window_margin : 0.0;
      out.rebuilds = attempt;
      return out;
    }
    if (built == Built::window_too_small) {
      window_margin *= 2.0;
    } else {
      margin *= 2.0;
    }
  }
  throw std::runtime_error("the periodic image margin did not converge: the bed is too sparse for a tessellation");
}

}  // namespace

bool parallel_tessellation_available() noexcept {
#ifdef CGAL_LINKED_WITH_TBB
  return true;
#else
  return false;
#endif
}

Tessellated tessellate(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, double initial_margin_m) {
  TessellationOptions options;
  options.initial_margin_m = initial_margin_m;
  return tessellate(bed, kind, z_lo, z_hi, options);
}

Tessellated tessellate(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, const TessellationOptions& options) {
  Region region;
  region.z_lo = z_lo;
  region.z_hi = z_hi;
  return tessellate_region(bed, kind, region, false, options);
}

std::vector<double> slab_bounds(double z_lo, double z_hi, int slabs) {
  if (slabs < 1) throw std::invalid_argument("the slab count must be at least 1");
  std::vector<double> b(static_cast<std::size_t>(slabs) + 1);
  b.front() = -kInf;
  b.back() = kInf;
  for (int k = 1; k < slabs; ++k) b[static_cast<std::size_t>(k)] = z_lo + (z_hi - z_lo) * k / slabs;
  return b;
}

Tessellated tessellate_slab(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, int slab,
                            const TessellationOptions& options) {
  if (options.slabs < 1) throw std::invalid_argument("the slab count must be at least 1");
  if (slab < 0 || slab >= options.slabs) throw std::invalid_argument("no such slab");
  if (options.slabs > 1 && bed.box.periodic[2]) throw std::invalid_argument("slabs need a bounded z axis (this bed is periodic in z)");
  if (options.slabs > 1 && !(std::isfinite(z_lo) && std::isfinite(z_hi) && z_lo < z_hi)) {
    throw std::invalid_argument("slabs need a finite analysed range in z");
  }
  const std::vector<double> b = slab_bounds(z_lo, z_hi, options.slabs);
  Region region;
  region.z_lo = z_lo;
  region.z_hi = z_hi;
  region.own_lo = b[static_cast<std::size_t>(slab)];
  region.own_hi = b[static_cast<std::size_t>(slab) + 1];
  return tessellate_region(bed, kind, region, options.slabs > 1, options);
}

int slabs_for_memory(const bed::Bed& bed, double z_lo, double z_hi, double memory_limit_bytes) {
  // Measured (bench/README.md): about 1 KiB per site for the triangulation, its point copy and
  // the facet list while it is built, the periodic images adding a fifth on a 240 D bed.
  constexpr double kBytesPerSite = 1200.0;
  if (!(memory_limit_bytes > 0.0)) throw std::invalid_argument("the memory limit must be positive");
  const double whole = kBytesPerSite * static_cast<double>(bed.size());
  if (whole <= memory_limit_bytes || bed.box.periodic[2] || !(z_hi > z_lo)) return 1;
  // A slab of thickness h sees h + 2 margins (2.5 D each) of the bed's height.
  double lo = bed.position.front().z, hi = lo;
  for (const Vec3& p : bed.position) {
    lo = std::min(lo, p.z);
    hi = std::max(hi, p.z);
  }
  const double height = std::max(hi - lo, 1e-300), margin = 5.0 * bed.max_radius();
  for (int slabs = 2; slabs <= 4096; ++slabs) {
    // The end slabs reach down to the floor and up to the surface; the others see their
    // thickness and a margin on each side.
    const double h = (z_hi - z_lo) / slabs;
    const double seen = std::max({(z_lo - lo) + h + margin, (hi - z_hi) + h + margin, h + 2.0 * margin});
    const double share = std::min(1.0, seen / height);
    if (whole * share <= memory_limit_bytes) return slabs;
  }
  throw std::invalid_argument("the memory limit is too small for one slab of this bed");
}

}  // namespace poresift::throats
