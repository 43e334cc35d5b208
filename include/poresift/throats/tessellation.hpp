#pragma once
// The tessellation of a bed's sphere centres that throat analysis runs on: weighted (regular,
// power) Delaunay with weights r^2 by default, correct for polydisperse beds; plain Delaunay of the
// centres for comparison with the literature. Built with CGAL (the .cpp is the only place CGAL
// appears).
//
// Periodic axes are handled by periodic images: every sphere within a margin of the box on a
// periodic axis is copied across, the finite point set is tessellated, and each facet or cell is
// kept exactly once: the instance whose smallest vertex, ordered by (sphere, image), is an
// original sphere (image 0). Translating a facet by a period translates all its images alike, so
// exactly one instance of each passes. The margin is checked, not assumed: every kept cell's
// empty (ortho)sphere must lie inside the copied region, else the margin grows and the
// tessellation is rebuilt. The check covers what the slab [z_lo, z_hi] that will be analysed
// rests on: the two cells of each facet whose centroid lies in it, and every cell around an
// original sphere in it or around a first vertex of such a facet (so that no facet of the bed is
// missing from the list, not only that the listed ones are right). At a free surface or a floor
// the hull's flat cells have huge circumspheres and are uncertain whatever the margin, and are
// excluded from analysis anyway.
// (CGAL's own periodic triangulations need a cubic box periodic in all three axes; the paper's
// beds are 20D x 20D x 30D, periodic in x and y only.)
//
// Canonical form. A facet's three sites are listed in (sphere, image) order, its two apexes too,
// and the facets by (sphere, image) of their sites: the triangulation of points is unique (CGAL
// breaks ties of cospherical points symbolically, by the points alone), but the order in which
// its cells are stored is not (CGAL's parallel insertion stores them in the order the threads
// make them), so the list and every number computed from a facet's vertices are the same
// whatever the thread count or slab count.
//
// Large beds. With threads > 1 and a build with TBB, a triangulation of at least
// kParallelMinSites sites is built by CGAL's parallel insertion. With slabs > 1 (a bounded z axis
// only), the bed is cut into slabs along z that are triangulated one at a time, each with the
// spheres within the margin above and below it (tessellate_slab): a facet belongs to the slab
// that holds its first vertex, and the margin is checked there as on the periodic axes, so that
// the union of the slabs' facets is the whole bed's facet list (tests/validation/
// test_tessellation_slabs.cpp). Only one slab's triangulation is in memory at a time.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/geometry/triad.hpp"
#include "poresift/run/enum_names.hpp"

namespace poresift::throats {

enum class Tessellation : std::uint8_t { weighted_delaunay, delaunay };
// "weighted" (the power diagram, weights r^2) or "delaunay": the CLI's and Python's names.
inline constexpr std::array<run::NamedValue<Tessellation>, 2> kTessellationNames{
    {{"weighted", Tessellation::weighted_delaunay}, {"delaunay", Tessellation::delaunay}}};

struct TessellationFacet {
  std::array<std::uint32_t, 3> site;  // the facet's triangle
  std::array<std::uint32_t, 2> apex;  // the opposite vertices of the two cells that share it
};

struct TessellationOptions {
  // Threads of CGAL's parallel triangulation; 1: one thread, 0: every core. It changes the speed
  // only. Without TBB in the build the triangulation runs on one thread whatever this says.
  int threads = 1;
  // Slabs along z, triangulated one at a time (bounded memory); 1: the whole bed at once.
  int slabs = 1;
  double initial_margin_m = 0.0;  // 0: 2.5 times the largest diameter
  // The margin of spheres above and below a slab, checked and grown apart from the periodic
  // images' margin; 0: the same as initial_margin_m.
  double initial_slab_margin_m = 0.0;
};

// Below this many sites a parallel triangulation does not pay for its locks.
inline constexpr std::size_t kParallelMinSites = 50000;
// Whether this build has CGAL's parallel triangulation (TBB).
bool parallel_tessellation_available() noexcept;

// The slabs, for a bed of n_spheres that should be tessellated within memory_limit_bytes: an
// estimate of the memory a triangulation takes per site (with the margins' copies), so that each
// slab fits. 1 when the whole bed fits.
int slabs_for_memory(const bed::Bed& bed, double z_lo, double z_hi, double memory_limit_bytes);

struct Tessellated {
  // Sites: the bed's spheres and their periodic images, as spheres in space.
  std::vector<Sphere> site;
  std::vector<std::uint32_t> site_sphere;  // index of the bed sphere each site copies
  std::vector<std::array<std::int16_t, 3>> site_image;  // and which periodic image it is

  // The facets, cells and spheres listed are those whose first vertex (in (sphere, image)
  // order) lies in [own_z_lo, own_z_hi): all of them without slabs, the slab's with.
  double own_z_lo = 0.0;
  double own_z_hi = 0.0;

  // Every interior facet once; facets on the hull of the point set (one side unbounded) are not
  // listed: they are counted in hull_facets.
  std::vector<TessellationFacet> facets;
  std::size_t hull_facets = 0;

  // Cells kept once each, for invariants: their number and total volume.
  std::size_t cells = 0;
  double cell_volume_m3 = 0.0;
  // Kept facets counted from the kept cells' sides: each interior facet is shared by exactly two
  // cells, so on a fully periodic bed 4 * cells == 2 * facets.
  std::size_t cell_sides = 0;

  std::size_t hidden_spheres = 0;  // weighted Delaunay: spheres with an empty power cell (owned ones)
  double ghost_margin_m = 0.0;     // the margin finally used
  double slab_margin_m = 0.0;      // a slab's margin along z finally used (0 without slabs)
  int rebuilds = 0;                // times the margin had to grow
};

// initial_margin_m: 0 means 2.5 times the largest diameter.
Tessellated tessellate(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, double initial_margin_m = 0.0);
// The whole bed (options.slabs is not read) with options' threads and margin.
Tessellated tessellate(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, const TessellationOptions& options);

// The bounds of the slabs along z: slabs + 1 values, -inf, then [z_lo, z_hi] cut evenly, +inf.
std::vector<double> slab_bounds(double z_lo, double z_hi, int slabs);
// Slab `slab` of options.slabs over [z_lo, z_hi] (the analysed range; the first and last slabs
// reach down and up to the bed's ends). Throws std::invalid_argument for slabs < 1, a slab out of
// range, slabs > 1 on a periodic z axis or without a finite [z_lo, z_hi].
Tessellated tessellate_slab(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, int slab,
                            const TessellationOptions& options);

}  // namespace poresift::throats
