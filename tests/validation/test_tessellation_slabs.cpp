// Large-bed tessellation (throats/tessellation.hpp): cutting the bed into slabs along z and CGAL's
// parallel triangulation change neither the facets nor the throats. On the LIGGGHTS settled bed
// (1800 spheres) tiled 8 x 7 in x and y: 100,800 spheres, past kParallelMinSites, so that two
// threads do take CGAL's parallel path.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/throats/analysis.hpp"
#include "poresift/throats/tessellation.hpp"

namespace poresift::throats {
namespace {

const bed::Bed& big_bed() {
  static const bed::Bed b = bed::tile_xy(io::read_bed(PORESIFT_TEST_DATA_DIR "/liggghts/bed.dump"), 8, 7);
  return b;
}

// The analysed range, as analyze_throats takes it with the default bands.
std::pair<double, double> analysed_range(const bed::Bed& b) {
  const double D = b.reference_diameter();
  return {bed::bed_bottom(b) + 2.0 * D, bed::bed_top(b) - 2.0 * D};
}

// A facet by what it is, not by a triangulation's site numbers: (sphere, image) of its three
// sites and its two apexes, in the order the tessellation lists them.
using SiteId = std::tuple<std::uint32_t, std::int16_t, std::int16_t, std::int16_t>;
using FacetId = std::array<SiteId, 5>;

SiteId site_id(const Tessellated& t, std::uint32_t s) {
  return {t.site_sphere[s], t.site_image[s][0], t.site_image[s][1], t.site_image[s][2]};
}

// The facets with centroid in [z_lo, z_hi] (the ones analysed), in the listed order.
void append_analysed(const Tessellated& t, double z_lo, double z_hi, std::vector<FacetId>& out) {
  for (const auto& f : t.facets) {
    const double zc = (t.site[f.site[0]].center.z + t.site[f.site[1]].center.z + t.site[f.site[2]].center.z) / 3.0;
    if (zc < z_lo || zc > z_hi) continue;
    out.push_back({site_id(t, f.site[0]), site_id(t, f.site[1]), site_id(t, f.site[2]), site_id(t, f.apex[0]),
                   site_id(t, f.apex[1])});
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Field by field and bit for bit, in order.
void expect_same_throats(const ThroatAnalysis& a, const ThroatAnalysis& b) {
  ASSERT_EQ(a.throats.size(), b.throats.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.throats.size(); ++i) {
    const Throat& x = a.throats[i];
    const Throat& y = b.throats[i];
    const bool same = x.sphere == y.sphere && same_bits(x.center.x, y.center.x) && same_bits(x.center.y, y.center.y) &&
                      same_bits(x.center.z, y.center.z) && same_bits(x.radius_m, y.radius_m) && x.status == y.status &&
                      x.kind == y.kind && x.configuration == y.configuration && x.in_contact == y.in_contact;
    if (!same && differing++ < 5) ADD_FAILURE() << "throat " << i << " differs";
  }
  EXPECT_EQ(differing, 0u);
  EXPECT_EQ(a.hidden_spheres, b.hidden_spheres);
}

// The slabs' facets, gathered, are the whole bed's, each once. initial_margin_m is made too
// small on purpose: the check must catch it and grow the margin, or facets near the cuts would
// be wrong or missing.
void expect_union_is_whole(const bed::Bed& b, int slabs, double initial_margin_m, double initial_slab_margin_m) {
  const auto [z_lo, z_hi] = analysed_range(b);
  const Tessellated whole = tessellate(b, Tessellation::weighted_delaunay, z_lo, z_hi);
  std::vector<FacetId> want;
  append_analysed(whole, z_lo, z_hi, want);
  ASSERT_GT(want.size(), 10u * b.size() / 2);

  TessellationOptions options;
  options.slabs = slabs;
  options.initial_margin_m = initial_margin_m;
  options.initial_slab_margin_m = initial_slab_margin_m;
  std::vector<FacetId> got;
  int rebuilt = 0;
  for (int k = 0; k < options.slabs; ++k) {
    const Tessellated slab = tessellate_slab(b, Tessellation::weighted_delaunay, z_lo, z_hi, k, options);
    EXPECT_LT(slab.site.size(), whole.site.size()) << "slab " << k << " saw the whole bed";
    rebuilt += slab.rebuilds > 0 ? 1 : 0;
    append_analysed(slab, z_lo, z_hi, got);
  }
  EXPECT_GT(rebuilt, 0);
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  EXPECT_TRUE(std::adjacent_find(got.begin(), got.end()) == got.end()) << "a facet listed by two slabs";
  ASSERT_EQ(got.size(), want.size());
  EXPECT_TRUE(got == want);
}

TEST(TessellationSlabs, UnionOfSlabsIsTheWholeBedFacetForFacet) {
  const bed::Bed& b = big_bed();
  ASSERT_EQ(b.size(), 100800u);
  expect_union_is_whole(b, 4, 0.25 * b.reference_diameter(), 0.0);
}

// Only the margin along z too small (the periodic images' margin is the default): the slabs'
// own check must catch it (with both too small, the images' check alone would grow both).
TEST(TessellationSlabs, TheMarginAlongZIsCheckedOnItsOwn) {
  const bed::Bed b = bed::tile_xy(io::read_bed(PORESIFT_TEST_DATA_DIR "/liggghts/bed.dump"), 3, 3);
  expect_union_is_whole(b, 5, 0.0, 0.2 * b.reference_diameter());
}

TEST(TessellationSlabs, ThroatsDoNotDependOnSlabsOrThreads) {
  const bed::Bed& b = big_bed();
  AnalysisOptions one;
  const ThroatAnalysis reference = analyze_throats(b, one);
  ASSERT_GT(reference.throats.size(), b.size());
  EXPECT_EQ(reference.slabs, 1);

  AnalysisOptions slabs = one;
  slabs.slabs = 3;
  const ThroatAnalysis sliced = analyze_throats(b, slabs);
  EXPECT_EQ(sliced.slabs, 3);
  expect_same_throats(reference, sliced);

  AnalysisOptions two = one;
  two.threads = 2;
  expect_same_throats(reference, analyze_throats(b, two));

  // A memory limit too small for the whole bed picks slabs itself.
  AnalysisOptions limited = two;
  limited.memory_limit_gib = 0.06;
  const ThroatAnalysis budgeted = analyze_throats(b, limited);
  EXPECT_GT(budgeted.slabs, 1);
  expect_same_throats(reference, budgeted);
}

TEST(TessellationSlabs, PlainDelaunaySlabsMatchToo) {
  const bed::Bed b = bed::tile_xy(io::read_bed(PORESIFT_TEST_DATA_DIR "/liggghts/bed.dump"), 3, 3);
  AnalysisOptions one;
  one.tessellation = Tessellation::delaunay;
  AnalysisOptions sliced = one;
  sliced.slabs = 5;
  expect_same_throats(analyze_throats(b, one), analyze_throats(b, sliced));
}

TEST(TessellationSlabs, BadSlabRequestsAreRefused) {
  const bed::Bed& b = big_bed();
  const auto [z_lo, z_hi] = analysed_range(b);
  TessellationOptions options;
  options.slabs = 0;
  EXPECT_THROW(tessellate_slab(b, Tessellation::weighted_delaunay, z_lo, z_hi, 0, options), std::invalid_argument);
  options.slabs = 2;
  EXPECT_THROW(tessellate_slab(b, Tessellation::weighted_delaunay, z_lo, z_hi, 2, options), std::invalid_argument);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(tessellate_slab(b, Tessellation::weighted_delaunay, -inf, inf, 0, options), std::invalid_argument);
  AnalysisOptions a;
  a.slabs = 0;
  EXPECT_THROW(analyze_throats(b, a), std::invalid_argument);
  EXPECT_THROW(slab_bounds(0.0, 1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace poresift::throats
