#include "poresift/throats/analysis.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "poresift/bed/statistics.hpp"

namespace poresift::throats {

std::string_view to_string(Configuration c) noexcept {
  switch (c) {
    case Configuration::LLL: return "LLL";
    case Configuration::SLL: return "SLL";
    case Configuration::SSL: return "SSL";
    case Configuration::SSS: return "SSS";
  }
  return "LLL";
}

double size_ratio(const Throat& t, double reference_diameter_m) noexcept {
  if (t.status != ThroatStatus::open || !(t.radius_m > 0.0)) return std::numeric_limits<double>::infinity();
  return reference_diameter_m / (2.0 * t.radius_m);
}

namespace {

struct ThroatRules {
  bool periodic_z;
  double z_lo, z_hi;
  double small_below;
  bool sized;
  double touch_gap;
  bool clip_by_apexes;
};

// One throat per facet of `tess` whose centroid is in the analysed slab, appended to `out`.
void add_throats(const Tessellated& tess, const ThroatRules& r, std::vector<Throat>& out) {
  for (const auto& f : tess.facets) {
    const Sphere& a = tess.site[f.site[0]];
    const Sphere& b = tess.site[f.site[1]];
    const Sphere& c = tess.site[f.site[2]];
    const double zc = (a.center.z + b.center.z + c.center.z) / 3.0;
    if (!r.periodic_z && (zc < r.z_lo || zc > r.z_hi)) continue;
    FacetConstriction k = facet_constriction(a, b, c);
    if (r.clip_by_apexes) {
      clip_by_sphere(k, tess.site[f.apex[0]]);
      clip_by_sphere(k, tess.site[f.apex[1]]);
    }
    Throat t;
    t.sphere = {tess.site_sphere[f.site[0]], tess.site_sphere[f.site[1]], tess.site_sphere[f.site[2]]};
    t.center = k.center;
    t.radius_m = k.radius;
    t.status = k.status == ThroatStatus::degenerate ? ThroatStatus::sealed : k.status;
    t.kind = k.kind;
    int small = 0;
    for (const Sphere* s : {&a, &b, &c}) small += (r.sized && s->radius < r.small_below) ? 1 : 0;
    t.configuration = static_cast<Configuration>(small);
    auto touching = [&](const Sphere& p, const Sphere& q) { return norm(p.center - q.center) <= p.radius + q.radius + r.touch_gap; };
    t.in_contact = touching(a, b) && touching(a, c) && touching(b, c);
    out.push_back(t);
  }
}

// The slabs' throats, appended slab after slab, into the whole bed's order: each slab lists
// its facets by their first sphere, and each sphere's facets all belong to the slab that holds
// it, so a stable counting sort on the first sphere is that order. In place (a permutation
// walked cycle by cycle), because the throats of a 10^7-sphere bed take gigabytes.
void order_by_first_sphere(std::vector<Throat>& throats, std::size_t n_spheres) {
  if (throats.size() >= std::numeric_limits<std::uint32_t>::max()) throw std::runtime_error("too many throats (more than 4e9)");
  std::vector<std::uint32_t> dest(throats.size());
  {
    std::vector<std::uint32_t> next(n_spheres + 1, 0);
    for (const Throat& t : throats) ++next[t.sphere[0] + 1];
    for (std::size_t i = 0; i < n_spheres; ++i) next[i + 1] += next[i];
    for (std::size_t i = 0; i < throats.size(); ++i) dest[i] = next[throats[i].sphere[0]]++;
  }
  for (std::uint32_t i = 0; i < dest.size(); ++i) {
    while (dest[i] != i) {
      const std::uint32_t j = dest[i];
      std::swap(throats[i], throats[j]);
      std::swap(dest[i], dest[j]);
    }
  }
}

}  // namespace

ThroatAnalysis analyze_throats(const bed::Bed& bed, const AnalysisOptions& options) {
  ThroatAnalysis out;
  out.tessellation = options.tessellation;
  out.reference_diameter_m = bed.reference_diameter();
  const double D = out.reference_diameter_m;
  if (bed.box.periodic[2]) {
    out.z_lo = bed.box.lo.z;
    out.z_hi = bed.box.hi.z;
  } else {
    out.z_lo = bed::bed_bottom(bed) + options.exclude_bottom_D * D;
    out.z_hi = bed::bed_top(bed) - options.exclude_top_D * D;
  }
  if (options.slabs < 1) throw std::invalid_argument("the slab count must be at least 1");

  // On a periodic z axis every facet is analysed, once: the instance the tessellation keeps (its
  // smallest vertex an original sphere) may have its centroid just outside [lo, hi), so there is
  // no slab test at all (tests/property/test_throats_invariants.cpp caught the loss it caused).
  const bool periodic_z = bed.box.periodic[2];
  const double inf = std::numeric_limits<double>::infinity();
  const double t_lo = periodic_z ? -inf : out.z_lo, t_hi = periodic_z ? inf : out.z_hi;
  TessellationOptions topt;
  topt.threads = options.threads;
  topt.slabs = options.slabs;
  if (options.memory_limit_gib > 0.0 && !periodic_z && out.z_hi > out.z_lo) {
    topt.slabs = std::max(topt.slabs, slabs_for_memory(bed, out.z_lo, out.z_hi, options.memory_limit_gib * 1073741824.0));
  }
  if (periodic_z || !(out.z_hi > out.z_lo)) topt.slabs = 1;  // nothing to cut
  out.slabs = topt.slabs;

  const ThroatRules rules{periodic_z,
                          out.z_lo,
                          out.z_hi,
                          options.small_radius_below_m > 0.0 ? options.small_radius_below_m
                                                             : 0.5 * (bed.min_radius() + bed.max_radius()),
                          // A monodisperse bed has no small spheres: everything is L.
                          bed.max_radius() > bed.min_radius(),
                          options.contact_tolerance_D * D,
                          options.clip_by_apexes};

  for (int slab = 0; slab < topt.slabs; ++slab) {
    // One slab's triangulation at a time, freed before the next: only the throats are kept.
    const Tessellated tess = topt.slabs == 1 ? tessellate(bed, options.tessellation, t_lo, t_hi, topt)
                                             : tessellate_slab(bed, options.tessellation, t_lo, t_hi, slab, topt);
    out.interior_facets += tess.facets.size();
    out.hull_facets += tess.hull_facets;
    out.cells += tess.cells;
    out.cell_volume_m3 += tess.cell_volume_m3;
    out.cell_sides += tess.cell_sides;
    out.hidden_spheres += tess.hidden_spheres;
    out.ghost_margin_m = std::max(out.ghost_margin_m, tess.ghost_margin_m);
    if (slab == 0) {
      // Room for every slab's throats at the first slab's rate; capacity never written to is
      // address space only, not memory, and spares the copy a growing vector makes.
      out.throats.reserve(static_cast<std::size_t>(1.25 * static_cast<double>(tess.facets.size()) * topt.slabs) + 16);
    }
    add_throats(tess, rules, out.throats);
  }
  if (topt.slabs > 1) order_by_first_sphere(out.throats, bed.size());
  return out;
}

}  // namespace poresift::throats
