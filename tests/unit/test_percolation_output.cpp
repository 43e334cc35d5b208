// What `poresift percolate` takes from the library and io instead of writing itself: fines given as
// a bed (percolation::fines_from_bed) and the lines it prints at the end
// (io::percolation_summary_text).
#include <gtest/gtest.h>

#include <string>

#include "poresift/io/percolation_output.hpp"
#include "poresift/percolation/run.hpp"

using namespace poresift;

TEST(PercolationOutput, FinesFromABedKeepOrderRadiiAndVelocities) {
  bed::Bed b;
  b.add(1, 1, {0.0, 0.0, 0.01}, 0.001);
  b.add(2, 1, {0.001, 0.002, 0.02}, 0.0005);
  EXPECT_EQ(percolation::fines_from_bed(b)[1].velocity_m_s, Vec3{});  // none in the file: at rest
  b.velocity = {{0.0, 0.0, -1.0}, {0.5, 0.0, 0.0}};
  const auto fines = percolation::fines_from_bed(b);
  ASSERT_EQ(fines.size(), 2u);
  EXPECT_EQ(fines[1].position_m, (Vec3{0.001, 0.002, 0.02}));
  EXPECT_EQ(fines[1].radius_m, 0.0005);
  EXPECT_EQ(fines[0].velocity_m_s, (Vec3{0.0, 0.0, -1.0}));
  EXPECT_EQ(fines[0].angular_velocity_rad_s, Vec3{});
}

TEST(PercolationOutput, SummaryTextIsTheCommandsFourLines) {
  percolation::PercolationResult r;
  r.R = 7.0;
  r.n_fines = 150;
  r.bed_spheres = 108;
  r.time_s = 0.06;
  r.steps = 12000;
  r.wall_time_s = 2.0;
  r.fine_steps = 1800000;
  percolation::PopulationSample last;
  last.trapped_fraction = 0.25;
  last.passed_fraction = 0.5;
  last.mean_depth_over_D = 1.5;
  last.slow = 15;
  r.series.push_back(last);
  r.depth.normal = {3, 0.33, 0.235, 0.14, 0.0};
  r.depth.log_normal = {3, -1.521, 1.074, 0.147, 0.0};
  r.depth.preferred = "normal";
  EXPECT_EQ(io::percolation_summary_text(r, "bed.csv", "out"),
            "poresift percolate bed.csv: 150 fines (R = 7) through 108 bed spheres, t = 0.06 s (12000 steps) in 2 s, "
            "9e+05 fine-steps/s\n"
            "  trapped 0.2500  passed 0.5000  mean depth 1.5 D  slow (< 1 mm/s in the bed) 0.1000\n"
            "  depth distribution: normal mu 0.33 sigma 0.235 (KS 0.140), log-normal mu -1.521 sigma 1.074 (KS 0.147): "
            "normal\n"
            "  wrote out/\n");
}
