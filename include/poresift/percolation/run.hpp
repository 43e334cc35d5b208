#pragma once
// The percolation run of Vyas et al. (Secs. 2.2-2.3, 3.x) as a library object: fines released in a
// layer above the free surface of a frozen bed fall through it (FinesEngine); the population is
// sampled at regular times (PercolationRecorder: trapped and passed fractions, mean depth) and
// snapshotted at chosen times (positions, trapped flags, the depth distribution with its normal
// and log-normal fits). `poresift percolate` is this run with its options mapped onto
// PercolationConfig and io/percolation_output.hpp writing the result.
//
//   percolation::PercolationRun run(bed, config);
//   if (run.run(progress, stop) == run::Outcome::stopped) io::write_percolation_checkpoint(dir, run.checkpoint());
//   ... later: run.restore(io::read_percolation_checkpoint(path, run.config())); run.run(progress, stop);
//   const PercolationResult r = run.result();
//
// A run stopped and restored gives the result of one that never stopped, bit for bit (the
// engine's whole state, the recorder's window and the snapshots taken so far are in the
// checkpoint); only the wall time and the engine's counters of work are the sum of the parts.
//
// Spread over processes (`mpirun -np N poresift percolate`): given a run::Collective, every rank
// holds the whole bed (its own index) and a FinesEngine of one contiguous share of the fines,
// drawn as the whole population is drawn (fine i keeps its own streams whatever the split). At
// every sample the shares' states are gathered on rank 0, which alone keeps the recorder, the
// snapshots and the result, and at a stop the engine states too, joined into the checkpoint one
// process would write (FinesEngine::join_states), which restores under any number of ranks. Rank
// 0's result is thus bit for bit the one of one process, whatever the ranks and their threads
// (tests/cli/test_mpi_cli.py). A stop asked of any rank stops all at the same step. Every rank
// calls run(), and restore() with the same checkpoint; result() and checkpoint() are rank 0's.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/percolation/fines_engine.hpp"
#include "poresift/percolation/statistics.hpp"
#include "poresift/run/collective.hpp"
#include "poresift/run/control.hpp"
#include "poresift/run/enum_names.hpp"

namespace poresift::percolation {

// The fines' sizes about d_f = D / R, by number (bed::SizeDistribution's kinds).
enum class FineSizes { monodisperse, uniform, normal, log_normal };
inline constexpr std::array<run::NamedValue<FineSizes>, 4> kFineSizesNames{{{"monodisperse", FineSizes::monodisperse},
                                                                           {"uniform", FineSizes::uniform},
                                                                           {"normal", FineSizes::normal},
                                                                           {"log_normal", FineSizes::log_normal}}};
// At the floor: removed (counted as passed), released again at the top, or held by a wall.
inline constexpr std::array<run::NamedValue<FloorMode>, 3> kFloorModeNames{
    {{"remove", FloorMode::remove}, {"reenter", FloorMode::reenter}, {"wall", FloorMode::wall}}};

struct PercolationConfig {
  // Size ratio R = D / d_f (the median d_f of a distribution). With `fines` given, 0 takes R from
  // them (D / their mean diameter); another value must agree with them to 1e-6.
  double R = 0.0;
  std::size_t n_fines = 5000;
  // Fines given (centres, radii, velocities: e.g. a LIGGGHTS insertion); empty: n_fines released
  // at rest at random in the layer, their sizes from `sizes`.
  std::vector<Fine> fines;
  FineSizes sizes = FineSizes::monodisperse;
  double size_width = 0.0;  // uniform: half-width w; normal: sigma / d_f; log_normal: sigma of ln d
  double time_s = 1.5;
  std::uint64_t seed = 1;                  // release positions (and sizes of a distribution)
  double release_layer_over_D = 2.0;       // the layer's height above the free surface
  FloorMode floor = FloorMode::remove;
  contact::TangentialScheme scheme = contact::TangentialScheme::synchronized;
  double dt_s = 5e-6;
  bool exact = false;        // integrate fines at rest for good too (FinesEngine's rest window off)
  bool limit_force = true;   // no attractive normal force (LIGGGHTS's default is false)
  // The materials, one per side as LIGGGHTS's per-type properties give them (the paper's Sec. 3:
  // beds of E = 0.1-10 GPa, nu = 0.3 under fines of E = 5e7 Pa, nu = 0.4). A fine-bed contact takes
  // the pair of the two (Hertz-Mindlin: 1/E* = (1 - nu_f^2)/E_f + (1 - nu_b^2)/E_b, G* likewise; e,
  // mu geometric means, contact::mix_pair_coefficient); the floor (FloorMode::wall) is of the bed's
  // material. Set both: bed_material does not follow fine_material. The engine's time-step guard
  // is the fines' Rayleigh time on Hertz-Mindlin (the moving body's), the law's contact time of
  // the fine-bed and fine-floor pairs on a spring law; TimeStepReport's Hertz times (steps per
  // contact) are those of the fine-bed pair.
  contact::Material fine_material = paper_material;
  contact::Material bed_material = paper_material;
  int threads = 0;           // OpenMP threads (0: all); no result depends on it
  // Snapshot times; empty: 0.5, 1 and 1.5 s below time_s. time_s itself is always one. Each in
  // (0, time_s].
  std::vector<double> snapshot_times_s;
  double sample_interval_s = 0.005;        // the recorder's samples
  TrappingCriterion trapping{};
  double depth_bin_over_D = 0.5;           // the depth distributions' bins (the bed's layers are ~0.8 D apart)
  // Where the bed and the given fines came from (paths, for the summary and for a checkpoint's
  // identity; no file is read here).
  std::string bed_source;
  std::string fines_source;
};

struct PercolationSnapshot {
  double time_s = 0.0;
  std::vector<FineState> fines;        // every fine, passed ones included (status passed)
  std::vector<std::uint8_t> trapped;   // the recorder's flags at this time
  DepthDistribution depth;
};

struct PercolationResult {
  double R = 0.0;
  std::size_t n_fines = 0;
  std::size_t bed_spheres = 0;
  bed::Box box;
  double reference_diameter_m = 0.0;   // the bed's D
  double free_surface_z_m = 0.0;
  double floor_z_m = 0.0;
  std::size_t steps = 0;               // done so far
  double time_s = 0.0;                 // steps x dt
  std::vector<PopulationSample> series;
  std::vector<PercolationSnapshot> snapshots;  // those taken so far, in time order
  std::vector<FineState> fines;                // now
  Velocities velocities;
  DepthDistribution depth;                     // now
  EngineCounters counters;
  TimeStepReport time_step;
  std::size_t resumed_from_step = 0;   // the step this invocation started from (0: from the start)
  double wall_time_s = 0.0;            // of the stepping, summed over resumed parts
  std::uint64_t fine_steps = 0;        // fine-steps stepped, likewise (the speed: fine_steps / wall)
  int ranks = 1;                       // processes the fines were spread over
};

// Everything a stopped run needs to go on (io/percolation_output.hpp reads and writes it).
struct PercolationCheckpoint {
  std::size_t step = 0;
  std::vector<std::uint8_t> engine;    // FinesEngine::save_state
  PercolationRecorder::State recorder;
  std::vector<PercolationSnapshot> snapshots;
  double wall_time_s = 0.0;
  std::uint64_t fine_steps = 0;
};

class PercolationRun {
 public:
  // Validates the bed (spheres, periodic in x and y, bounded in z) and the config, draws or takes
  // the fines and builds the engine. Throws std::invalid_argument saying what is wrong (on every
  // rank, with rank 0's message or the first rank's that failed). `ranks`: spread over these
  // processes (file comment); null or of size 1: this process alone.
  PercolationRun(const bed::Bed& bed, PercolationConfig config, std::shared_ptr<run::Collective> ranks = nullptr);
  ~PercolationRun();
  PercolationRun(PercolationRun&&) noexcept;
  PercolationRun& operator=(PercolationRun&&) noexcept;

  // Steps to time_s, sampling and snapshotting on the way; returns early (stopped) after the
  // chunk in progress when `stop` asks. Calling it again goes on.
  run::Outcome run(const run::ProgressCallback& progress = {}, const run::StopToken& stop = {});

  // Spread over ranks: rank 0's, once run() has returned stopped (the shares' states are gathered
  // then); std::logic_error otherwise.
  PercolationCheckpoint checkpoint() const;
  // Continues from a checkpoint of the same config and bed (written by any number of ranks).
  // Throws std::invalid_argument if it does not fit (another number of fines, a step past time_s).
  void restore(const PercolationCheckpoint& checkpoint);

  PercolationResult result() const;
  bool finished() const noexcept;
  const PercolationConfig& config() const noexcept;  // R filled in from given fines
  std::size_t n_fines() const noexcept;              // the whole population's, on every rank
  int rank() const noexcept;                         // 0 alone
  int ranks() const noexcept;                        // 1 alone
  const FinesEngine& engine() const noexcept;        // this rank's share
  const bed::Bed& bed() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The bed a percolation run takes: spheres, periodic in x and y, bounded in z (the paper's).
// Throws std::invalid_argument saying what is wrong; PercolationRun's constructor calls it.
void check_bed(const bed::Bed& bed);

// Fines given as a bed (a LIGGGHTS insertion dump, say): its centres, radii and, when it has them,
// velocities, in the bed's order; what PercolationConfig::fines takes.
std::vector<Fine> fines_from_bed(const bed::Bed& bed);

// The bed's material of a run whose spheres differ from the fines in their elastic constants only,
// as `poresift percolate --bed-youngs E --bed-poisson nu` and Python's percolate(bed_youngs=,
// bed_poisson=) give it: the fines' material with E and nu replaced where given (neither: the
// fines' own, one material for both sides). No check here; PercolationRun validates the result.
contact::Material bed_material_from(const contact::Material& fines, std::optional<double> youngs_modulus_pa,
                                    std::optional<double> poisson_ratio);

// The snapshot times of a config: its list (or the default), time_s added, sorted, duplicates
// (within 1e-12 s) removed. Throws std::invalid_argument for a time outside (0, time_s].
std::vector<double> snapshot_times(const PercolationConfig& config);

}  // namespace poresift::percolation
