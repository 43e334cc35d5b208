#pragma once
// The dynamic state of a DEM run (dem::DynamicState: step, last forces and torques, tangential
// springs, walls) as a text file, so that an interrupted run resumes bit for bit. With the
// particles' positions and velocities (a poresift bed CSV with velocities, io/bed_csv.hpp) it is
// a whole checkpoint.
//
// Format "# poresift dem state v2" (v1, the same without order records, is read too): comma-separated records, one per line, numbers with 17
// significant digits (they read back bit for bit); '#' lines are comments.
//   step,N
//   force,P,FX,FY,FZ,TX,TY,TZ          one per particle, in particle order (N, N m)
//   pair,I,J,HX,HY,HZ                  a non-zero tangential spring between particles I < J (m)
//   wall_spring,P,W,HX,HY,HZ           a non-zero tangential spring of particle P on wall W (m)
//   wall,W,POSITION,VELOCITY           one per wall, in wall order (m, m/s)
//   order,A,P                          the engine's internal slot A holds particle P; one per
//                                      particle in slot order, or none (the given order)
// Indices are 0-based, as in dem::Particles.
#include <filesystem>

#include "poresift/dem/simulation.hpp"

namespace poresift::io {

// Written atomically (io/csv.hpp write_file_atomically).
void write_dem_state(const std::filesystem::path& path, const dem::DynamicState& state);
// Throws io::InputError (file:line, what was expected) on a malformed file. Whether the state
// fits a simulation is for dem::Simulation::restore to check.
dem::DynamicState read_dem_state(const std::filesystem::path& path);

}  // namespace poresift::io
