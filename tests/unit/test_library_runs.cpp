// The runs as library objects (run/control.hpp): started, stopped by a StopToken, checkpointed
// through io/, restored into a fresh object and finished from C++ alone, with the result of a run
// that never stopped, bit for bit.
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "lattice_bed.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/bed_output.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/percolation_output.hpp"
#include "poresift/io/scene_output.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/packing/scene_run.hpp"
#include "poresift/percolation/run.hpp"
#include "poresift/study/bed_recipe_run.hpp"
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

// Writes to dir the checkpoint of a run of `written`, stopped before its first chunk, and expects
// a run of `reading` to refuse it, naming `key`.
void expect_checkpoint_refused(const std::filesystem::path& dir, const bed::Bed& bed,
                               const percolation::PercolationConfig& written,
                               const percolation::PercolationConfig& reading, const std::string& key) {
  std::atomic<int> stop_flag = 1;
  percolation::PercolationRun first(bed, written);
  ASSERT_EQ(first.run({}, run::StopToken(&stop_flag)), run::Outcome::stopped);
  io::write_percolation_checkpoint(dir, first);
  percolation::PercolationRun second(bed, reading);
  try {
    (void)io::read_percolation_checkpoint(dir / "checkpoint.json", second);
    ADD_FAILURE() << "a checkpoint of another " << key << " was taken";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST_F(LibraryRuns, PercolationCheckpointOfAnotherConfigIsRefusedNamingTheKey) {
  const bed::Bed bed = test_support::lattice_bed();
  auto other = small_percolation();
  other.seed = 12;
  expect_checkpoint_refused(dir_, bed, small_percolation(), other, "seed");
  // A truncated state file is refused, not read past its end.
  std::filesystem::resize_file(dir_ / "checkpoint.bin", 20);
  percolation::PercolationRun third(bed, small_percolation());
  EXPECT_THROW((void)io::read_percolation_checkpoint(dir_ / "checkpoint.json", third), io::InputError);
}

// The materials are part of a run's identity: a checkpoint of another bed material is refused,
// naming the key; one written before the key existed (one material, the paper's) is taken by a
// run of the default materials only.
TEST_F(LibraryRuns, PercolationCheckpointOfOtherMaterialsIsRefused) {
  const bed::Bed bed = test_support::lattice_bed();
  auto stiff = small_percolation();
  stiff.bed_material = percolation::bed_material_from(stiff.fine_material, 1e9, 0.3);
  auto stiffer = stiff;
  stiffer.bed_material.youngs_modulus_pa = 1e10;
  expect_checkpoint_refused(dir_, bed, stiff, stiffer, "materials");
  expect_checkpoint_refused(dir_, bed, stiff, small_percolation(), "materials");
  percolation::PercolationRun same(bed, stiff);
  EXPECT_NO_THROW(same.restore(io::read_percolation_checkpoint(dir_ / "checkpoint.json", same)));

  // An older checkpoint.json: no "materials" in its identity.
  std::atomic<int> stop_flag = 1;
  percolation::PercolationRun plain(bed, small_percolation());
  ASSERT_EQ(plain.run({}, run::StopToken(&stop_flag)), run::Outcome::stopped);
  io::write_percolation_checkpoint(dir_, plain);
  const auto path = dir_ / "checkpoint.json";
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  ASSERT_TRUE(j["run"].contains("materials"));
  j["run"].erase("materials");
  std::ofstream(path) << j.dump(2);
  percolation::PercolationRun plain_again(bed, small_percolation());
  EXPECT_NO_THROW(plain_again.restore(io::read_percolation_checkpoint(path, plain_again)));
  percolation::PercolationRun stiff_again(bed, stiff);
  EXPECT_THROW((void)io::read_percolation_checkpoint(path, stiff_again), io::InputError);
}

TEST_F(LibraryRuns, PercolationConfigIsValidatedWithAMessage) {
  const bed::Bed bed = test_support::lattice_bed();
  auto bad = small_percolation();
  bad.R = 0.5;
  EXPECT_THROW(percolation::PercolationRun(bed, bad), std::invalid_argument);
  bad = small_percolation();
  bad.snapshot_times_s = {0.5};  // past time_s
  EXPECT_THROW(percolation::PercolationRun(bed, bad), std::invalid_argument);
  bad = small_percolation();
  bad.bed_material.poisson_ratio = 0.7;
  try {
    percolation::PercolationRun run(bed, bad);
    FAIL() << "a bed of nu = 0.7 was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bed_material: Poisson's ratio"), std::string::npos) << e.what();
  }
  bed::Bed closed = bed;
  closed.box.periodic = {false, false, false};
  try {
    percolation::PercolationRun run(closed, small_percolation());
    FAIL() << "a bed without periodic sides was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("periodic in x and y"), std::string::npos) << e.what();
  }
}

// A bed recipe of the paper's, scaled down to 200 spheres (seconds), from C++ alone.
packing::BedRecipe small_recipe(const char* name) {
  packing::BedRecipe r = io::read_bed_config(std::filesystem::path(PORESIFT_SOURCE_DIR) / "studies/beds" / name);
  packing::set_particles(r, 200);
  r.settling.threads = r.compression.threads = 1;
  r.output.throats = true;
  return r;
}

void expect_same_bed(const bed::Bed& a, const bed::Bed& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i].x, b.position[i].x) << i;
    EXPECT_EQ(a.position[i].y, b.position[i].y) << i;
    EXPECT_EQ(a.position[i].z, b.position[i].z) << i;
    EXPECT_EQ(a.radius[i], b.radius[i]) << i;
  }
}

void check_bed_stop_and_resume(const std::filesystem::path& dir, const char* recipe, std::size_t stop_after_reports,
                               bool stops_while_growing) {
  study::BedRecipeRun whole(small_recipe(recipe));
  ASSERT_EQ(whole.run(), run::Outcome::finished);
  const study::BedRecipeResult& want = whole.result();

  std::atomic<int> stop_flag = 0;
  std::size_t reports = 0;
  study::BedRecipeRun first(small_recipe(recipe));
  const run::Outcome outcome = first.run(
      [&](const run::Progress&) {
        if (++reports == stop_after_reports) stop_flag = 15;
      },
      run::StopToken(&stop_flag));
  ASSERT_EQ(outcome, run::Outcome::stopped) << "the run ended after " << reports << " reports";
  EXPECT_FALSE(first.finished());
  EXPECT_EQ(first.checkpoint().packing.has_value(), stops_while_growing);
  io::write_bed_checkpoint(dir, first);

  study::BedRecipeRun second(small_recipe(recipe));
  second.restore(io::read_bed_checkpoint(dir / "checkpoint.json", second.recipe()));
  ASSERT_EQ(second.run(), run::Outcome::finished);
  const study::BedRecipeResult& got = second.result();
  EXPECT_TRUE(got.resumed);
  expect_same_bed(got.protocol.bed, want.protocol.bed);
  EXPECT_EQ(got.protocol.summary.packing_fraction, want.protocol.summary.packing_fraction);
  EXPECT_EQ(got.protocol.summary.mean_overlap_over_D, want.protocol.summary.mean_overlap_over_D);
  EXPECT_EQ(got.overlap_pdf.counts, want.overlap_pdf.counts);
  ASSERT_TRUE(got.throats && want.throats);
  EXPECT_EQ(got.throats->Pp, want.throats->Pp);
}

TEST_F(LibraryRuns, SettlingBedStoppedCheckpointedAndResumedIsTheUninterruptedBed) {
  check_bed_stop_and_resume(dir_, "settled-w0.2.toml", 3, false);
}

TEST_F(LibraryRuns, CompressedBedStoppedWhileTheLsPackingGrowsIsResumedBitForBit) {
  check_bed_stop_and_resume(dir_, "ls-E1e9-P1e3.toml", 2, true);
}

TEST_F(LibraryRuns, BedCheckpointOfAnotherRecipeIsRefused) {
  std::atomic<int> stop_flag = 0;
  std::size_t reports = 0;
  study::BedRecipeRun first(small_recipe("settled-w0.toml"));
  ASSERT_EQ(first.run([&](const run::Progress&) { if (++reports == 2) stop_flag = 2; }, run::StopToken(&stop_flag)),
            run::Outcome::stopped);
  io::write_bed_checkpoint(dir_, first);
  EXPECT_THROW((void)io::read_bed_checkpoint(dir_ / "checkpoint.json", small_recipe("settled-w0.2.toml")), io::InputError);
  // The same recipe with another seed: the run refuses the checkpoint.
  packing::BedRecipe other = small_recipe("settled-w0.toml");
  packing::set_seed(other, 99);
  study::BedRecipeRun second(other);
  EXPECT_THROW(second.restore(io::read_bed_checkpoint(dir_ / "checkpoint.json", other)), std::invalid_argument);
}

// The golden set's scene (tests/regression/inputs/scene.toml: lattices, random insertion, one
// sphere, a frozen group, a floor and a servo lid, rolling friction, tracks), 400 steps.
packing::SceneConfig small_scene() {
  packing::SceneConfig c = io::read_scene_toml(PORESIFT_SOURCE_DIR "/tests/regression/inputs/scene.toml");
  c.steps = 400;
  c.output.timeseries_every = 50;
  c.output.vtk_every = 100;
  c.config.threads = 1;
  return c;
}

// What a caller sees of a scene run: the rows and the snapshot steps.
struct RecordingObserver final : packing::SceneObserver {
  std::vector<packing::SceneSample> rows;
  std::vector<packing::TrackSample> tracks;
  std::vector<std::size_t> snapshots;
  void sampled(const packing::SceneSample* row, std::span<const packing::TrackSample> t) override {
    if (row != nullptr) rows.push_back(*row);
    tracks.insert(tracks.end(), t.begin(), t.end());
  }
  void snapshot(std::size_t step, const dem::Simulation&) override { snapshots.push_back(step); }
};

void expect_same_vectors(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x) << what << ' ' << i;
    EXPECT_EQ(a[i].y, b[i].y) << what << ' ' << i;
    EXPECT_EQ(a[i].z, b[i].z) << what << ' ' << i;
  }
}

TEST_F(LibraryRuns, SceneStoppedCheckpointedAndResumedIsTheUninterruptedRun) {
  packing::SceneRun whole(small_scene());
  RecordingObserver whole_seen;
  ASSERT_EQ(whole.run({}, {}, &whole_seen), run::Outcome::finished);
  const packing::SceneResult want = whole.result();
  EXPECT_EQ(want.step, 400u);
  ASSERT_EQ(want.series.size(), 9u);   // steps 0, 50, ..., 400
  EXPECT_EQ(want.tracks.size(), 27u);  // 3 tracked particles
  EXPECT_EQ(whole_seen.snapshots, (std::vector<std::size_t>{0, 100, 200, 300, 400}));
  EXPECT_EQ(want.series_columns.size(), want.series[0].values.size());

  // Stopped from the progress callback past 40 %, after the first snapshot.
  std::atomic<int> stop_flag = 0;
  packing::SceneRun first(small_scene());
  RecordingObserver first_seen;
  const run::Outcome outcome = first.run(
      [&](const run::Progress& p) {
        EXPECT_GE(p.fraction, 0.0);
        EXPECT_LE(p.fraction, 1.0);
        if (p.fraction > 0.4) stop_flag = 15;
      },
      run::StopToken(&stop_flag), &first_seen);
  ASSERT_EQ(outcome, run::Outcome::stopped);
  EXPECT_FALSE(first.finished());
  const packing::SceneResult part = first.result();
  EXPECT_GT(part.step, 100u);
  EXPECT_LT(part.step, 400u);
  io::write_scene_checkpoint(dir_, first);

  // A fresh object of the same scene continues from the files.
  packing::SceneRun second(small_scene());
  second.restore(io::read_scene_checkpoint(dir_ / "checkpoint.json", second));
  RecordingObserver second_seen;
  ASSERT_EQ(second.run({}, {}, &second_seen), run::Outcome::finished);
  const packing::SceneResult got = second.result();
  EXPECT_EQ(got.resumed_from_step, part.step);
  EXPECT_EQ(got.step, want.step);
  EXPECT_EQ(got.steps, want.step - part.step);

  const dem::Particles &a = second.simulation().particles(), &b = whole.simulation().particles();
  expect_same_vectors(a.position_m, b.position_m, "position");
  expect_same_vectors(a.velocity_m_s, b.velocity_m_s, "velocity");
  expect_same_vectors(a.angular_velocity_rad_s, b.angular_velocity_rad_s, "angular velocity");
  expect_same_vectors(a.force_n, b.force_n, "force");
  for (std::size_t w = 0; w < whole.simulation().walls().size(); ++w)
    EXPECT_EQ(second.simulation().walls()[w].position_m, whole.simulation().walls()[w].position_m) << w;
  EXPECT_EQ(got.kinetic_energy.total(), want.kinetic_energy.total());
  EXPECT_EQ(got.contacts.mean_overlap_over_d, want.contacts.mean_overlap_over_d);

  // The series of the two parts, one after the other, is the uninterrupted run's, bit for bit.
  std::vector<packing::SceneSample> joined = part.series;
  joined.insert(joined.end(), got.series.begin(), got.series.end());
  ASSERT_EQ(joined.size(), want.series.size());
  for (std::size_t k = 0; k < joined.size(); ++k) {
    EXPECT_EQ(joined[k].step, want.series[k].step) << k;
    EXPECT_EQ(joined[k].values, want.series[k].values) << k;
  }
  std::vector<packing::TrackSample> tracks = part.tracks;
  tracks.insert(tracks.end(), got.tracks.begin(), got.tracks.end());
  ASSERT_EQ(tracks.size(), want.tracks.size());
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    EXPECT_EQ(tracks[k].particle, want.tracks[k].particle) << k;
    EXPECT_EQ(tracks[k].position_m.z, want.tracks[k].position_m.z) << k;
    EXPECT_EQ(tracks[k].force_n.z, want.tracks[k].force_n.z) << k;
  }
  // What the observers saw is what the results hold; the snapshots likewise split.
  EXPECT_EQ(first_seen.rows.size() + second_seen.rows.size(), whole_seen.rows.size());
  std::vector<std::size_t> snapshots = first_seen.snapshots;
  snapshots.insert(snapshots.end(), second_seen.snapshots.begin(), second_seen.snapshots.end());
  EXPECT_EQ(snapshots, whole_seen.snapshots);
}

TEST_F(LibraryRuns, SceneCheckpointOfAnotherSceneIsRefusedNamingTheFile) {
  std::atomic<int> stop_flag = 1;  // stops before the first step
  packing::SceneRun first(small_scene());
  ASSERT_EQ(first.run({}, run::StopToken(&stop_flag)), run::Outcome::stopped);
  EXPECT_EQ(first.step(), 0u);
  io::write_scene_checkpoint(dir_, first);

  packing::SceneRun other(io::read_scene_toml(PORESIFT_SOURCE_DIR "/studies/dem/settle-small.toml"));
  try {
    (void)io::read_scene_checkpoint(dir_ / "checkpoint.json", other);
    FAIL() << "a checkpoint of 127 particles was taken by a scene of " << other.config().particles.size();
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file, dir_ / "checkpoint.json") << e.what();  // its walls (2) are not the scene's (1)
    EXPECT_NE(std::string(e.what()).find("not this scene's checkpoint"), std::string::npos) << e.what();
  }
  // A step past the run's end is refused by restore.
  packing::SceneCheckpoint c = first.checkpoint();
  c.step = c.state.step = 401;
  packing::SceneRun again(small_scene());
  EXPECT_THROW(again.restore(c), std::invalid_argument);
}

}  // namespace
