// Lubachevsky–Stillinger growth of the paper's bed (Sec. 3.2) to jamming: 10,000 equal spheres,
// D = 4 mm, 16 D x 16 D periodic in x and y with walls in z at the height where phi = 0.64 would
// fill the box (packing::box_for_packing_fraction), and the same spheres in a periodic cube of the
// same volume. Grown at gamma = 1e-2 from phi = 0.2 (random sequential addition) until the
// reduced pressure passes 1e12 (Skoge et al.'s criterion). One run per case (Iterations(1)):
// real_time_ns is the wall time of the whole generation, placement included. Target: under two
// minutes per case on the 2-core VM.
// Usage: bench_ls_growth [--spheres N] [--gamma G] [--pressure P] [Google Benchmark flags]
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "one_line_json.hpp"
#include "poresift/packing/ls_growth.hpp"

namespace {

std::size_t g_spheres = 10000;
double g_growth_rate = 1e-2;
double g_jamming_pressure = 1e12;
constexpr double kD = 0.004;  // m

poresift::packing::LsOptions paper_bed_options(bool walls_in_z) {
  poresift::packing::LsOptions o;
  o.relative_diameters.assign(g_spheres, 1.0);
  // The side scales with N^(1/3) so that --spheres keeps the paper's aspect ratio.
  const double side_over_d = 16.0 * std::cbrt(static_cast<double>(g_spheres) / 10000.0);
  o.box = poresift::packing::box_for_packing_fraction(o.relative_diameters, {kD, side_over_d, 0.64, true});
  if (!walls_in_z) {
    const double side = std::cbrt(o.box.volume());
    o.box.hi = {side, side, side};
    o.box.periodic = {true, true, true};
  }
  o.growth_rate = g_growth_rate;
  o.jamming_pressure = g_jamming_pressure;
  o.seed = 20260101;
  return o;
}

void BM_LsJam(benchmark::State& state) {
  const bool walls_in_z = state.range(0) == 1;
  poresift::packing::LsResult r;
  for (auto _ : state) {
    r = poresift::packing::generate_ls_packing(paper_bed_options(walls_in_z));
    benchmark::DoNotOptimize(r.packing_fraction);
  }
  state.SetLabel(walls_in_z ? "walls_in_z" : "periodic");
  state.counters["spheres"] = static_cast<double>(g_spheres);
  state.counters["growth_rate"] = g_growth_rate;
  state.counters["packing_fraction"] = r.packing_fraction;
  state.counters["reduced_pressure"] = r.reduced_pressure;
  state.counters["jammed"] = r.stop_reason == poresift::packing::LsStopReason::jammed ? 1.0 : 0.0;
  state.counters["events"] = static_cast<double>(r.events);
  state.counters["collisions"] = static_cast<double>(r.collisions);
  state.counters["events_per_second"] = static_cast<double>(r.events) / r.wall_time_s;
  state.counters["diameter_mm"] = 1e3 * r.bed.reference_diameter_m;
  state.counters["growth_wall_time_s"] = r.wall_time_s;  // run() alone, without the random placement
}
// Nanoseconds (the default unit): one_line_json.hpp labels the time real_time_ns.
BENCHMARK(BM_LsJam)->ArgName("walls_in_z")->Arg(1)->Arg(0)->Iterations(1)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--spheres") == 0 && has_value) {
      g_spheres = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::strcmp(argv[i], "--gamma") == 0 && has_value) {
      g_growth_rate = std::strtod(argv[++i], nullptr);
    } else if (std::strcmp(argv[i], "--pressure") == 0 && has_value) {
      g_jamming_pressure = std::strtod(argv[++i], nullptr);
    } else {
      rest.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(rest.size());
  return poresift::bench::run_benchmarks(n, rest.data(), "ls_growth");
}
