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
// tessellation is rebuilt. The check covers the cells and facets whose centroid lies in the slab
// [z_lo, z_hi] that will be analysed: at a free surface or a floor the hull's flat cells have
// huge circumspheres and are uncertain whatever the margin, and are excluded from analysis anyway. (CGAL's own periodic triangulations need a cubic box periodic in all
// three axes; the paper's beds are 20D x 20D x 30D, periodic in x and y only.)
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

struct Tessellated {
  // Sites: the bed's spheres and their periodic images, as spheres in space.
  std::vector<Sphere> site;
  std::vector<std::uint32_t> site_sphere;  // index of the bed sphere each site copies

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

  std::size_t hidden_spheres = 0;  // weighted Delaunay: spheres with an empty power cell
  double ghost_margin_m = 0.0;     // the margin finally used
  int rebuilds = 0;                // times the margin had to grow
};

// initial_margin_m: 0 means 2.5 times the largest diameter.
Tessellated tessellate(const bed::Bed& bed, Tessellation kind, double z_lo, double z_hi, double initial_margin_m = 0.0);

}  // namespace poresift::throats
