#pragma once
// Pore throats of a packing: one constriction per interior facet of the tessellation of the
// sphere centres (after Reboul, Vincens & Cambou 2008, as the paper does), restricted to the
// bulk of the bed, away from its floor and free surface.
//
// Policy for the hard cases (each has a test):
// - Apollonius centre outside the facet's triangle: the constriction is the widest place in the
//   triangle, on an edge (geometry/facet_constriction.hpp, kind `edge`).
// - Overlapping spheres (deformed beds): the sections overlap in the plane; the constriction is
//   the widest place left, and `sealed` (radius 0, closed to every fine) once none is.
// - A fourth sphere intruding into the facet's circle: the apexes of the two cells that share
//   the facet are checked and the circle shrinks to their clearance (kind `clipped`).
// - Degenerate (flat) facets are closed.
// - Facets that lie inside one pore: a tessellation of a crystal is not unique where more than
//   four centres are cospherical (the square face of a simple cubic cell is split by a diagonal
//   facet in an arbitrary direction). Those facets are kept, as any tessellation-based analysis
//   keeps them; they are wider than the true throats and do not change where P_p reaches 1 or
//   the narrowest throat.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/geometry/facet_constriction.hpp"
#include "poresift/throats/tessellation.hpp"

namespace poresift::throats {

// The sizes of a throat's three spheres in a bidisperse bed (Sec. 2.3 of the paper): by the
// number of small spheres, whatever their state of contact.
enum class Configuration : std::uint8_t { LLL = 0, SLL = 1, SSL = 2, SSS = 3 };
inline constexpr std::array<Configuration, 4> kConfigurations{Configuration::LLL, Configuration::SLL,
                                                              Configuration::SSL, Configuration::SSS};
std::string_view to_string(Configuration c) noexcept;

struct AnalysisOptions {
  Tessellation tessellation = Tessellation::weighted_delaunay;
  // Bands excluded at the floor and at the free surface, in units of D, measured from the
  // lowest sphere bottom and the highest sphere top. Ignored on a periodic z axis. The default,
  // 2 D each, keeps the layering near a wall and the loose surface out of the statistics.
  double exclude_bottom_D = 2.0;
  double exclude_top_D = 2.0;
  // Two spheres touch when their gap is at most this fraction of D (settled beds of stiff
  // spheres overlap by < 1e-3 D; a gap of 1e-4 D is invisible to a fine).
  double contact_tolerance_D = 1e-4;
  // Radius below which a sphere counts as small (S) for configurations; 0: the midpoint of the
  // bed's radius range.
  double small_radius_below_m = 0.0;
  bool clip_by_apexes = true;
  // Large beds (throats/tessellation.hpp); neither changes a result, only the time and memory.
  // Threads of the tessellation: 1 one, 0 every core.
  int threads = 1;
  // Slabs along z tessellated one at a time; with memory_limit_gib > 0, at least as many as keep
  // one slab's triangulation within it (slabs_for_memory).
  int slabs = 1;
  double memory_limit_gib = 0.0;
};

struct Throat {
  std::array<std::uint32_t, 3> sphere{};  // indices into the bed
  Vec3 center;
  double radius_m = 0.0;  // 0 when closed
  ThroatStatus status = ThroatStatus::open;
  ConstrictionKind kind = ConstrictionKind::apollonius;
  Configuration configuration = Configuration::LLL;
  bool in_contact = false;  // all three pairs touch
};

// R_throat = D / d_p: a fine of size ratio R = D / d_f passes the throat when R > R_throat.
// +inf for a closed throat.
double size_ratio(const Throat& throat, double reference_diameter_m) noexcept;

struct ThroatAnalysis {
  std::vector<Throat> throats;  // in the analysed region, in a deterministic order
  double reference_diameter_m = 0.0;
  double z_lo = 0.0;  // the analysed slab (facet centroids inside it)
  double z_hi = 0.0;
  Tessellation tessellation = Tessellation::weighted_delaunay;
  // From the tessellation, for diagnostics and invariants.
  std::size_t interior_facets = 0;
  std::size_t hull_facets = 0;
  std::size_t cells = 0;
  double cell_volume_m3 = 0.0;
  std::size_t cell_sides = 0;
  std::size_t hidden_spheres = 0;
  double ghost_margin_m = 0.0;
  int slabs = 1;  // the slabs the tessellation was cut into
};

ThroatAnalysis analyze_throats(const bed::Bed& bed, const AnalysisOptions& options = {});

}  // namespace poresift::throats
