#pragma once
// A DEM scene run as a library object: the particles, materials, walls and box of a scene (what
// io/scene_toml.hpp fills from SCENE.toml, or any C++ caller directly) stepped by dem::Simulation
// to the end, sampling the time series and the tracked particles every `timeseries_every` steps and
// handing snapshot states to the caller every `vtk_every` steps. `poresift dem` is this run with
// its options mapped onto SceneConfig and io/scene_output.hpp writing what it produces.
//
//   packing::SceneRun run(config);
//   io::SceneFiles files(dir, run, resuming);      // a SceneObserver: streams the CSVs, writes snapshots
//   if (run.run(progress, stop, &files) == run::Outcome::stopped) io::write_scene_checkpoint(dir, run);
//   ... later: run.restore(io::read_scene_checkpoint(path, run)); run.run(progress, stop, &files);
//   const SceneResult r = run.result();
//
// A run stopped and restored continues bit for bit as if it had never stopped: the checkpoint
// holds the particles' positions and velocities and dem::DynamicState (the last forces, the
// springs, the walls, the engine's internal order). The samples before the stop are not in the
// checkpoint: they went to the observer (the CLI's files, which a resumed run appends to).
//
// Why packing/: a scene drives dem::Simulation as the bed protocols do, and its particle blocks
// (lattices, random insertion) are placed here: the reader returns them as typed blocks with their
// file lines (packing/scene_particles.hpp), and SceneRun places them first (place_particles), so
// that a block that does not fit is still reported at its file line.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/simulation.hpp"
#include "poresift/dem/walls.hpp"
#include "poresift/geometry/vec3.hpp"
#include "poresift/packing/scene_particles.hpp"
#include "poresift/run/control.hpp"

namespace poresift::packing {

// What a time-series row holds: groups of columns (scene_series_columns names them).
enum class SeriesQuantity { time, kinetic_energy, contacts, overlap, walls, stress };

struct SceneOutput {
  std::size_t timeseries_every = 1000;  // steps between samples (0: none)
  std::vector<SeriesQuantity> timeseries{SeriesQuantity::time,  SeriesQuantity::kinetic_energy,
                                         SeriesQuantity::contacts, SeriesQuantity::overlap,
                                         SeriesQuantity::walls, SeriesQuantity::stress};
  std::size_t vtk_every = 0;       // steps between snapshots (0: none)
  std::vector<std::size_t> track;  // particles whose state is sampled with the time series
};

struct SceneConfig {
  std::filesystem::path source;  // the scene file (or the name given to io::parse_scene_toml)
  std::vector<std::string> material_names;  // parallel to materials
  std::vector<contact::Material> materials;
  dem::Particles particles;  // with its GroupTable; spheres given directly come first
  std::vector<ParticleBlock> blocks;  // then these, in order, once placed (place_particles; SceneRun does)
  std::vector<dem::Wall> walls;
  bed::Box box;
  dem::SimulationConfig config;
  std::size_t steps = 0;  // the run length, from step 0
  std::uint64_t seed = 1;  // of the blocks' placement (lattice jitter, random insertion)
  SceneOutput output;
};

// One time-series row: the values of the columns scene_series_columns names, in that order
// (counts and steps as doubles: exact below 2^53).
struct SceneSample {
  std::size_t step = 0;
  std::vector<double> values;
};

// One tracked particle at a sample step (SI units; particle: 0-based index in the given order).
struct TrackSample {
  std::size_t step = 0;
  double time_s = 0.0;
  std::size_t particle = 0;
  Vec3 position_m, velocity_m_s, angular_velocity_rad_s, force_n;
};

// What a caller is given as the run goes (the CLI's io::SceneFiles writes it to files). Called on
// the run's thread, between steps.
class SceneObserver {
 public:
  virtual ~SceneObserver() = default;
  // A sample step (step % timeseries_every == 0): its row, when the scene has series columns, and
  // the tracked particles (empty when none are tracked).
  virtual void sampled(const SceneSample* row, std::span<const TrackSample> tracks) = 0;
  // A snapshot step (step % vtk_every == 0): the simulation as it is at that step.
  virtual void snapshot(std::size_t step, const dem::Simulation& simulation) = 0;
};

struct SceneResult {
  std::size_t particles = 0;
  std::size_t step = 0;               // where the run is (from step 0)
  std::size_t steps = 0;              // stepped by this object (since it was built or restored)
  std::size_t resumed_from_step = 0;  // the step this object started from
  double simulated_time_s = 0.0;      // step x dt
  double wall_time_s = 0.0;           // of this object's stepping
  double particle_steps_per_second = 0.0;  // particles x steps / wall_time_s (inf or NaN when no time passed)
  dem::KineticEnergy kinetic_energy;
  dem::ContactStatistics contacts;
  std::size_t neighbor_builds = 0;
  std::vector<std::string> series_columns;
  std::vector<SceneSample> series;    // the rows taken by this object, in step order
  std::vector<TrackSample> tracks;    // likewise, per sample step in track order
};

// Everything a stopped run needs to go on (io/scene_output.hpp reads and writes it).
struct SceneCheckpoint {
  std::size_t step = 0;
  // Per particle in the given order: what the scene's particles must match (radius, group) and
  // the state they take.
  std::vector<double> radius_m;
  std::vector<std::uint32_t> group;
  std::vector<Vec3> position_m, velocity_m_s, angular_velocity_rad_s;
  dem::DynamicState state;  // state.step == step; its walls are the walls' positions and velocities
};

class SceneRun {
 public:
  // Places the config's blocks (place_particles: PlacementError names a block that does not fit)
  // and builds the simulation; throws std::invalid_argument with what the engine refuses (the
  // time-step guard, a box too small for the cutoff, ...) or a tracked index out of range.
  explicit SceneRun(SceneConfig config);
  ~SceneRun();
  SceneRun(SceneRun&&) noexcept;
  SceneRun& operator=(SceneRun&&) noexcept;

  // Steps to config.steps, sampling and snapshotting on the way (step 0 too, unless the run was
  // restored or already went past it); returns early (stopped) after the step in progress when
  // `stop` asks. Calling it again goes on.
  run::Outcome run(const run::ProgressCallback& progress = {}, const run::StopToken& stop = {},
                   SceneObserver* observer = nullptr);

  SceneCheckpoint checkpoint() const;
  // Continues from a checkpoint of the same scene: rebuilds the simulation from its particles and
  // walls and restores the dynamic state. Throws std::invalid_argument if it does not fit (other
  // particles, walls, a step past config.steps).
  void restore(const SceneCheckpoint& checkpoint);

  SceneResult result() const;
  bool finished() const noexcept;
  std::size_t step() const noexcept;
  const SceneConfig& config() const noexcept;
  const dem::Simulation& simulation() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The time-series columns of a scene, in the order of SceneSample::values.
std::vector<std::string> scene_series_columns(const SceneConfig& config);

}  // namespace poresift::packing
