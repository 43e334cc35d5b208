// Packed-bed generation, end to end, the paper's beds (packing/settling.hpp, packing/compression.hpp):
//   BM_SettledBed     the w = 0 settled bed: 15,000 spheres, D = 5 mm, 20 D x 20 D, lattice
//                     release, k_n = 1e4 N/m settle -> 2e5 N/m FIRE (studies/beds/settled-w0.toml)
//   BM_CompressedBed  the E = 1 GPa, P = 1e3 Pa bed: 10,000 spheres, D = 4 mm, 16 D x 16 D,
//                     LS growth (gamma = 1e-2) then servo compression with FIRE; the LS and DEM
//                     parts are reported separately (ls_wall_time_s, dem_wall_time_s)
//   BM_PeerDeckBed    our protocol on the problem of the LIGGGHTS peer deck
//                     (tests/data/liggghts/bed.in: 1800 spheres, 10 D x 10 D, e = 0.8, mu = 0.5),
//                     to set beside that deck's time to a settled bed (bench/run_liggghts_bed.sh)
// on 1 and 2 threads. real_time_ns is the wall time of one whole generation (Iterations(1); the
// median of --reps repetitions, default 1). Goal: each of the paper's beds in under 3 minutes on
// 2 cores.
// Usage: bench_bed [--settle-particles N] [--ls-particles N] [--reps R] [Google Benchmark flags]
//   e.g. --benchmark_filter=Settled to run one case.
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "one_line_json.hpp"
#include "poresift/packing/compression.hpp"
#include "poresift/packing/settling.hpp"

namespace {

std::size_t g_settle_particles = 15000;
std::size_t g_ls_particles = 10000;
int g_reps = 1;

void report(benchmark::State& state, const poresift::packing::ProtocolResult& r) {
  const auto& s = r.summary;
  std::size_t steps = 0;
  for (const auto& st : r.stages) steps += st.steps;
  state.counters["particles"] = static_cast<double>(s.n_particles);
  state.counters["threads"] = static_cast<double>(state.range(0));
  state.counters["packing_fraction"] = s.packing_fraction;
  state.counters["height_over_D"] = s.height_over_D;
  state.counters["mean_overlap_over_D"] = s.mean_overlap_over_D;
  state.counters["max_overlap_over_D"] = s.max_overlap_over_D;
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["wall_time_s"] = r.wall_time_s;
  for (std::size_t i = 0; i < r.stages.size(); ++i) {
    state.counters["stage" + std::to_string(i) + "_steps"] = static_cast<double>(r.stages[i].steps);
    state.counters["stage" + std::to_string(i) + "_wall_time_s"] = r.stages[i].wall_time_s;
  }
}

void BM_SettledBed(benchmark::State& state) {
  poresift::packing::SettlingOptions o = poresift::packing::with_particles(poresift::packing::SettlingOptions{}, g_settle_particles);
  o.threads = static_cast<int>(state.range(0));
  poresift::packing::ProtocolResult r;
  for (auto _ : state) r = poresift::packing::settle_bed(o);
  report(state, r);
}

void BM_PeerDeckBed(benchmark::State& state) {
  // bed.in: 1800 spheres of D = 5 mm, L = 10 D, e = 0.8, mu = 0.5 (its Hertz E = 5e7 has no
  // counterpart in the linear protocol).
  poresift::packing::SettlingOptions o;
  o.particles = 1800;
  o.side_x_over_D = o.side_y_over_D = 10.0;
  o.material.restitution = 0.8;
  o.material.friction = 0.5;
  o.threads = static_cast<int>(state.range(0));
  poresift::packing::ProtocolResult r;
  for (auto _ : state) r = poresift::packing::settle_bed(o);
  report(state, r);
}

void BM_CompressedBed(benchmark::State& state) {
  poresift::packing::CompressionOptions o = poresift::packing::with_particles(poresift::packing::CompressionOptions{}, g_ls_particles);
  o.material.youngs_modulus_pa = 1e9;
  o.pressure_pa = 1e3;
  o.threads = static_cast<int>(state.range(0));
  poresift::packing::CompressionResult r;
  for (auto _ : state) r = poresift::packing::compress_bed(o);
  report(state, r.protocol);
  const auto& st = r.protocol.stages;
  state.counters["ls_wall_time_s"] = st.empty() ? 0.0 : st.front().wall_time_s;
  state.counters["dem_wall_time_s"] = st.size() > 1 ? st.back().wall_time_s : 0.0;
  state.counters["wall_pressure_pa"] = r.protocol.summary.wall_pressure_pa;
  state.counters["sigma_zz_pa"] = r.protocol.summary.stress_pa[2][2];
}

void register_all() {
  for (auto* b : {benchmark::RegisterBenchmark("BM_SettledBed", BM_SettledBed),
                  benchmark::RegisterBenchmark("BM_CompressedBed", BM_CompressedBed),
                  benchmark::RegisterBenchmark("BM_PeerDeckBed", BM_PeerDeckBed)}) {
    b->ArgName("threads")->Arg(1)->Arg(2)->Iterations(1)->Repetitions(g_reps)->UseRealTime();  // nanoseconds: one_line_json.hpp labels the time real_time_ns
    if (g_reps > 1) b->ReportAggregatesOnly(true);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const auto value = [&](const char* flag) -> const char* {
      const std::size_t n = std::strlen(flag);
      if (std::strcmp(argv[i], flag) == 0 && i + 1 < argc) return argv[++i];
      if (std::strncmp(argv[i], flag, n) == 0 && argv[i][n] == '=') return argv[i] + n + 1;
      return nullptr;
    };
    if (const char* v = value("--settle-particles")) g_settle_particles = std::strtoull(v, nullptr, 10);
    else if (const char* v2 = value("--ls-particles")) g_ls_particles = std::strtoull(v2, nullptr, 10);
    else if (const char* v3 = value("--reps")) g_reps = std::atoi(v3);
    else rest.push_back(argv[i]);
  }
  register_all();
  int n = static_cast<int>(rest.size());
  return poresift::bench::run_benchmarks(n, rest.data(), "bed");
}
