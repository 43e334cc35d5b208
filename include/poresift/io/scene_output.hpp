#pragma once
// The files of a DEM scene run (packing/scene_run.hpp), and its checkpoint.
//
// SceneFiles, the run's observer, writes as the run goes:
//   timeseries.csv        one row per sample step: scene_series_columns (when the scene has columns)
//   tracks.csv            the tracked particles' position, velocity, angular velocity, force per sample step
//   snapshot_SSSSSS.vtp   the particles at a snapshot step (group, force magnitude), for ParaView
// The two CSVs grow row by row, so a long run can be watched; a resumed run appends to those of
// the run it resumes. write_scene_outputs then writes, each whole or not at all:
//   final.csv             the particles at the end (poresift's bed format, with velocities)
//   summary.json          scene_summary_json: every number of the result
//
// The checkpoint: checkpoint.csv (the particles, bed format with velocities and angular
// velocities), checkpoint_state.csv (the last forces, the springs, the walls, the internal order:
// io/dem_state.hpp) and checkpoint.json (what they are: step, time, walls, the scene).
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "poresift/io/csv.hpp"
#include "poresift/packing/scene_run.hpp"

namespace poresift::io {

class SceneFiles final : public packing::SceneObserver {
 public:
  // Opens DIR/timeseries.csv and DIR/tracks.csv where the run's scene asks for them: new files,
  // or, with `resume`, continued where they exist. Throws std::runtime_error naming a file that
  // cannot be written.
  SceneFiles(const std::filesystem::path& dir, const packing::SceneRun& run, bool resume);
  void sampled(const packing::SceneSample* row, std::span<const packing::TrackSample> tracks) override;
  void snapshot(std::size_t step, const dem::Simulation& simulation) override;
  void close();  // flushes and closes the CSVs (also on destruction)

 private:
  std::filesystem::path dir_;
  std::unique_ptr<CsvAppender> series_, tracks_;
};

// "snapshot_SSSSSS.vtp" of a snapshot step.
void write_scene_snapshot(const std::filesystem::path& path, const dem::Simulation& simulation);

// final.csv and summary.json of a finished run.
void write_scene_outputs(const std::filesystem::path& dir, const packing::SceneRun& run, std::string_view out_label);

// summary.json's object (scene: the config's source as given; out: the output folder as the user
// named it); indent < 0: on one line.
std::string scene_summary_json(const packing::SceneRun& run, const packing::SceneResult& result,
                               std::string_view out_label, int indent);

void write_scene_checkpoint(const std::filesystem::path& dir, const packing::SceneRun& run);
// Reads a checkpoint.json and the files it names, refusing (io::InputError naming the file) one
// that is not a poresift dem checkpoint, a malformed one, or one whose particles or walls are not
// those of the run's scene. Whether the state fits the simulation is for SceneRun::restore.
packing::SceneCheckpoint read_scene_checkpoint(const std::filesystem::path& path, const packing::SceneRun& run);

}  // namespace poresift::io
