// DEM throughput on the settling problem of the LIGGGHTS peer deck
// (tests/data/liggghts/bed.in): 1800 spheres, D = 5 mm, in a 10D x 10D x 40D box periodic
// in x and y, floor at z = 0, E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5, rho = 2500 kg/m^3,
// dt = 5e-6 s, skin 0.2 D, released at rest at random non-overlapping positions with z in
// [2D, 39D] (fixed seed). A fixed number of steps (default 150,000 = 0.75 s, about as long as the deck
// takes to settle: the fall, the impacts and the settling; --steps N) from release,
// on 1 and 2 threads: particle-steps/s = 1800 x steps / wall time of the steps (setup excluded).
// bench/run_liggghts_settle.sh runs LIGGGHTS on the same problem and prints the ratio.
// BM_DemSettledBed: the deck's settled bed (bed.data) restarted with every sphere mobile, for
// --dense-steps N steps (default 5000): the contact-dominated end of settling.
//
// The scene is given as TOML and parsed by io::parse_scene_toml, the path `poresift dem` takes,
// so that the benchmark times exactly what the command line runs.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "one_line_json.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/packing/scene_particles.hpp"

namespace {

std::size_t g_steps = 150000;
std::size_t g_dense_steps = 5000;
int g_repetitions = 3;

// bed.in: L = 10D, Lz = 40D, insertion region z in [2D, 39D] with whole spheres inside
// (insert/pack all_in yes), neighbor 0.001 bin (skin 0.2 D), floor wall/gran zplane 0.
constexpr const char* kScene = R"(
[simulation]
dt = 5e-6
steps = 0
gravity = [0, 0, -9.81]
skin = 0.001
seed = 32452843
[box]
lo = [0, 0, 0]
hi = [0.05, 0.05, 0.2]
periodic = "xy"
[materials.paper]
youngs_modulus = 5e7
poisson_ratio = 0.4
restitution = 0.8
friction = 0.5
density = 2500
[[walls]]
axis = "z"
side = "lo"
position = 0.0
material = "paper"
[[particles.random]]
count = 1800
radius = 0.0025
lo = [0, 0, 0.01]
hi = [0.05, 0.05, 0.195]
material = "paper"
)";

// The settled bed the LIGGGHTS deck wrote (PORESIFT_BENCH_DATA_DIR/bed.data, by default
// tests/data/liggghts/bed.data), every sphere
// mobile again: the dense, contact-dominated regime (about 3 contacts per sphere stay closed
// every step), where the contact law, not the bookkeeping, sets the cost.
std::string settled_scene() {
  std::string s = kScene;
  const std::string::size_type at = s.find("[[particles.random]]");
  s.resize(at);
  s += "[[particles.file]]\npath = \"" PORESIFT_BENCH_DATA_DIR "/bed.data\"\nmaterial = \"paper\"\n";
  return s;
}

void run_scene(benchmark::State& state, const std::string& toml, std::size_t steps) {
  poresift::packing::SceneConfig scene =
      poresift::packing::place_particles(poresift::io::parse_scene_toml(toml, "bench_dem_settle.toml"));
  scene.config.threads = static_cast<int>(state.range(0));
  const double n = static_cast<double>(scene.particles.size());
  double ke = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    poresift::dem::Simulation sim = poresift::io::build_simulation(scene);
    state.ResumeTiming();
    sim.run(steps);
    state.PauseTiming();
    ke = sim.kinetic_energy().total();
    state.ResumeTiming();
  }
  const double total = static_cast<double>(state.iterations()) * static_cast<double>(steps);
  state.counters["particle_steps_per_second"] = benchmark::Counter(n * total, benchmark::Counter::kIsRate);
  state.counters["particles"] = n;
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["threads"] = static_cast<double>(state.range(0));
  state.counters["final_kinetic_energy_j"] = ke;
}
void BM_DemSettle(benchmark::State& state) { run_scene(state, kScene, g_steps); }
void BM_DemSettledBed(benchmark::State& state) { run_scene(state, settled_scene(), g_dense_steps); }

// 1 and 2 threads, one iteration per repetition (a run is long), the median of --reps N (default
// 3) reported. UseRealTime: nanoseconds, which one_line_json.hpp labels real_time_ns.
void thread_counts(benchmark::internal::Benchmark* b) {
  b->ArgName("threads")->Arg(1)->Arg(2)->Iterations(1)->Repetitions(g_repetitions)->ReportAggregatesOnly(true)->UseRealTime();
}

}  // namespace

int main(int argc, char** argv) {
  // --steps N, --dense-steps N and --reps N are ours; everything else goes to Google Benchmark.
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--steps") == 0 && i + 1 < argc) {
      g_steps = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::strncmp(argv[i], "--steps=", 8) == 0) {
      g_steps = std::strtoull(argv[i] + 8, nullptr, 10);
    } else if (std::strcmp(argv[i], "--dense-steps") == 0 && i + 1 < argc) {
      g_dense_steps = std::strtoull(argv[++i], nullptr, 10);
    } else if (std::strcmp(argv[i], "--reps") == 0 && i + 1 < argc) {
      char* end = nullptr;
      const long reps = std::strtol(argv[++i], &end, 10);
      g_repetitions = reps >= 1 && reps <= 1000 && *end == '\0' ? static_cast<int>(reps) : 0;
      if (g_repetitions < 1) {
        std::fprintf(stderr, "bench_dem_settle: --reps must be a whole number from 1 to 1000 (got %s)\n", argv[i]);
        return 2;
      }
    } else {
      rest.push_back(argv[i]);
    }
  }
  // Registered here, after --reps is read.
  benchmark::RegisterBenchmark("BM_DemSettledBed", BM_DemSettledBed)->Apply(thread_counts);
  benchmark::RegisterBenchmark("BM_DemSettle", BM_DemSettle)->Apply(thread_counts);
  int n = static_cast<int>(rest.size());
  return poresift::bench::run_benchmarks(n, rest.data(), "dem_settle");
}
