// The runs as library objects (run/control.hpp): started, stopped by a StopToken, checkpointed
// through io/, restored into a fresh object and finished from C++ alone, with the result of a run
// that never stopped, bit for bit.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lattice_bed.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/percolation_output.hpp"
#include "poresift/percolation/run.hpp"
#include "scratch_dir.hpp"

namespace {

using namespace poresift;
using LibraryRuns = test_support::ScratchDirTest;

percolation::PercolationConfig small_percolation() {
  percolation::PercolationConfig c;
  c.R = 7.0;
  c.n_fines = 80;
  c.time_s = 0.03;
  c.seed = 11;
  c.threads = 1;
  c.snapshot_times_s = {0.01, 0.02};
  c.sample_interval_s = 0.0025;
  c.trapping = {0.005, 0.01};
  c.bed_source = "lattice";
  return c;
}

void expect_same_fines(const std::vector<percolation::FineState>& a, const std::vector<percolation::FineState>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position_m.x, b[i].position_m.x) << i;
    EXPECT_EQ(a[i].position_m.y, b[i].position_m.y) << i;
    EXPECT_EQ(a[i].position_m.z, b[i].position_m.z) << i;
    EXPECT_EQ(a[i].velocity_m_s.z, b[i].velocity_m_s.z) << i;
    EXPECT_EQ(a[i].status, b[i].status) << i;
    EXPECT_EQ(a[i].first_exit_step, b[i].first_exit_step) << i;
  }
}

TEST_F(LibraryRuns, PercolationStoppedCheckpointedAndResumedIsTheUninterruptedRun) {
  const bed::Bed bed = test_support::lattice_bed();
  percolation::PercolationRun whole(bed, small_percolation());
  ASSERT_EQ(whole.run(), run::Outcome::finished);
  const percolation::PercolationResult want = whole.result();
  ASSERT_EQ(want.snapshots.size(), 3u);  // 0.01, 0.02 and the end

  // Stopped from the progress callback once past the first snapshot.
  std::atomic<int> stop_flag = 0;
  std::size_t reports = 0;
  percolation::PercolationRun first(bed, small_percolation());
  const run::Outcome outcome = first.run(
      [&](const run::Progress& p) {
        ++reports;
        EXPECT_GE(p.fraction, 0.0);
        EXPECT_LE(p.fraction, 1.0);
        if (p.fraction > 0.45) stop_flag = 2;
      },
      run::StopToken(&stop_flag));
  ASSERT_EQ(outcome, run::Outcome::stopped);
  EXPECT_FALSE(first.finished());
  const percolation::PercolationResult part = first.result();
  EXPECT_LT(part.steps, want.steps);
  EXPECT_GE(part.snapshots.size(), 1u);
  EXPECT_GT(reports, 0u);
  io::write_percolation_checkpoint(dir_, first);

  // A fresh object of the same config continues from the files.
  percolation::PercolationRun second(bed, small_percolation());
  second.restore(io::read_percolation_checkpoint(dir_ / "checkpoint.json", second));
  ASSERT_EQ(second.run(), run::Outcome::finished);
  const percolation::PercolationResult got = second.result();
  EXPECT_EQ(got.resumed_from_step, part.steps);
  EXPECT_EQ(got.steps, want.steps);
  expect_same_fines(got.fines, want.fines);
  ASSERT_EQ(got.series.size(), want.series.size());
  for (std::size_t k = 0; k < want.series.size(); ++k) {
    EXPECT_EQ(got.series[k].trapped_fraction, want.series[k].trapped_fraction) << k;
    EXPECT_EQ(got.series[k].mean_depth_over_D, want.series[k].mean_depth_over_D) << k;
  }
  ASSERT_EQ(got.snapshots.size(), want.snapshots.size());
  for (std::size_t k = 0; k < want.snapshots.size(); ++k) {
    EXPECT_EQ(got.snapshots[k].time_s, want.snapshots[k].time_s);
    expect_same_fines(got.snapshots[k].fines, want.snapshots[k].fines);
    EXPECT_EQ(got.snapshots[k].trapped, want.snapshots[k].trapped);
    EXPECT_EQ(got.snapshots[k].depth.normal.mu, want.snapshots[k].depth.normal.mu);
  }
  EXPECT_EQ(got.depth.log_normal.sigma, want.depth.log_normal.sigma);
  EXPECT_EQ(got.velocities.passed, want.velocities.passed);
}

TEST_F(LibraryRuns, PercolationCheckpointOfAnotherConfigIsRefusedNamingTheKey) {
  const bed::Bed bed = test_support::lattice_bed();
  std::atomic<int> stop_flag = 1;  // stops before the first chunk
  percolation::PercolationRun first(bed, small_percolation());
  ASSERT_EQ(first.run({}, run::StopToken(&stop_flag)), run::Outcome::stopped);
  io::write_percolation_checkpoint(dir_, first);

  auto other = small_percolation();
  other.seed = 12;
  percolation::PercolationRun second(bed, other);
  try {
    (void)io::read_percolation_checkpoint(dir_ / "checkpoint.json", second);
    FAIL() << "a checkpoint of seed 11 was taken by a run of seed 12";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  // A truncated state file is refused, not read past its end.
  std::filesystem::resize_file(dir_ / "checkpoint.bin", 20);
  percolation::PercolationRun third(bed, small_percolation());
  EXPECT_THROW((void)io::read_percolation_checkpoint(dir_ / "checkpoint.json", third), io::InputError);
}

TEST_F(LibraryRuns, PercolationConfigIsValidatedWithAMessage) {
  const bed::Bed bed = test_support::lattice_bed();
  auto bad = small_percolation();
  bad.R = 0.5;
  EXPECT_THROW(percolation::PercolationRun(bed, bad), std::invalid_argument);
  bad = small_percolation();
  bad.snapshot_times_s = {0.5};  // past time_s
  EXPECT_THROW(percolation::PercolationRun(bed, bad), std::invalid_argument);
  bed::Bed closed = bed;
  closed.box.periodic = {false, false, false};
  try {
    percolation::PercolationRun run(closed, small_percolation());
    FAIL() << "a bed without periodic sides was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("periodic in x and y"), std::string::npos) << e.what();
  }
}

}  // namespace
