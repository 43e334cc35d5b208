#pragma once
// The files of a percolation run (percolation/run.hpp), and its checkpoint.
//
// write_percolation_outputs(dir, run) writes, every file whole or not at all:
//   summary.json              percolation_summary_json: every number of the result
//   timeseries.csv            trapped / passed fractions, mean depth, ... at every sample
//   snapshot_tT.csv           the fines present at time T (positions, velocities, depth, status, trapped)
//   depth_tT.csv              their number distribution vs depth, with the normal and log-normal fits
//   fines_tT.vtp, bed.vtp     for ParaView; fines.pvd lists the fines_t*.vtp as one time series
//   exits.csv                 every fine that reached the floor: entry and exit times
// (T: the time in seconds with four decimals, time_tag). The figures (plots/percolation.py) read
// these files.
//
// The checkpoint is checkpoint.json (the step, the config's identity, the speed counters) beside
// checkpoint.bin (the engine's whole state, the recorder's window, the snapshots so far; native
// byte order: a checkpoint is read back on the machine that wrote it).
#include <filesystem>
#include <string>
#include <string_view>

#include "poresift/percolation/run.hpp"

namespace poresift::io {

struct PercolationOutputOptions {
  bool vtk = true;        // the .vtp files and fines.pvd
  std::string out_label;  // the output folder as the user named it, for summary.json
};

// Everything above, from the run's result (the snapshots it took, its final state).
void write_percolation_outputs(const std::filesystem::path& dir, const percolation::PercolationRun& run,
                               const PercolationOutputOptions& options);
// One snapshot's snapshot_tT.csv, depth_tT.csv and (vtk) fines_tT.vtp; what an interrupted run
// writes of the snapshots it has.
void write_percolation_snapshot(const std::filesystem::path& dir, const percolation::PercolationResult& result,
                                const percolation::PercolationSnapshot& snapshot, bool vtk);

// What a stopped run leaves beside its checkpoint (write_percolation_checkpoint): the snapshots it
// has taken so far (write_percolation_snapshot each).
void write_percolation_stopped(const std::filesystem::path& dir, const percolation::PercolationRun& run, bool vtk);

// The lines `poresift percolate` prints at the end (each ending in "\n"): fines, bed, time and
// speed; the last sample's trapped and passed fractions; the depth distribution's fits; where the
// files went. bed_label, out_label: the bed file and the output folder as the user named them.
std::string percolation_summary_text(const percolation::PercolationResult& result, std::string_view bed_label,
                                     std::string_view out_label);

// summary.json's object; indent < 0: on one line.
std::string percolation_summary_json(const percolation::PercolationConfig& config,
                                     const percolation::PercolationResult& result, std::string_view out_label,
                                     int indent);

// "0.5000": the T of the snapshot files.
std::string time_tag(double time_s);

void write_percolation_checkpoint(const std::filesystem::path& dir, const percolation::PercolationRun& run);
// Reads DIR/checkpoint.json and the checkpoint.bin beside it, refusing (io::InputError naming the
// file) one that is not a percolation checkpoint, is truncated, or was written by a run whose
// config differs from `config` in anything that changes the result (the key is named; the
// materials too, and a checkpoint from before they were recorded is of the default materials).
percolation::PercolationCheckpoint read_percolation_checkpoint(const std::filesystem::path& path,
                                                               const percolation::PercolationRun& run);

}  // namespace poresift::io
