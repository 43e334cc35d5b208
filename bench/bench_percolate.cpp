// The fines engine's throughput on the LIGGGHTS percolation deck (tests/data/liggghts/
// percolate.in): the settled bed bed.data (1800 spheres, D = 5 mm, 10D x 10D periodic, floor at
// z = 0), 5000 fines of R = 6 or 7 at exactly the positions LIGGGHTS inserts them on one process
// (fines_init_R{6,7}_np1.dump), E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5, rho = 2500,
// dt = 5e-6 s, for 1 s (200,000 steps). bench/run_liggghts_percolate.sh runs LIGGGHTS on the same
// problem in the same session and prints the ratios.
//
// Reported: fine-steps/s = fines present x steps / wall time of the stepping (setup excluded, as
// LIGGGHTS's "Loop time" excludes it), the median of --reps repetitions, per thread count, and per
// core (divided by the threads). The contact law is LIGGGHTS's by default (standard tangential
// history, attractive normal force allowed, the floor a wall): --scheme synchronized and
// --limit-force switch to poresift's defaults.
//
// Options: --R 6,7  --threads 1,2  --time 1.0  --reps 3  --bed PATH  --fines-dump PATTERN (with {R})
//          (default: PORESIFT_BENCH_DATA_DIR, a CMake cache variable, tests/data/liggghts unless set)
//          --fines N --seed S (release N fines in the deck's layer instead of reading the dump)
//          --tile K (the bed repeated K x K times in x and y, e.g. 2: 20D x 20D, 7200 spheres)
//          --scheme standard|synchronized  --limit-force  --exact  --block N
//          --skin F --cell F (the bed index's skin and cell edge in units of D; engine defaults 0.2, 0.3)
//          --law-only (only the contact-law microbenchmark below, no runs)
// Each result also carries the cost of one contact-law evaluation on one core (law_ns_per_evaluation:
// percolation::contact_law_seconds_per_evaluation, the engine's own vectorised kernel, median of 5)
// and the run's arithmetic limit: its pair_evaluations x that / threads (law_limit_s), the time the
// contact law alone needs, against which median_wall_s is compared (docs/percolation.md).
// Prints one line of JSON (bench/README.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "poresift/io/bed_file.hpp"
#include "poresift/percolation/fines_engine.hpp"
#include "poresift/percolation/statistics.hpp"

namespace {

using namespace poresift;

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::size_t at = 0;
  while (at <= s.size()) {
    const std::size_t comma = s.find(',', at);
    v.push_back(std::atof(s.substr(at, comma == std::string::npos ? std::string::npos : comma - at).c_str()));
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return v;
}

bed::Bed tiled(const bed::Bed& b, int k) {
  if (k <= 1) return b;
  bed::Bed t;
  t.box = b.box;
  t.box.hi.x = b.box.lo.x + k * b.box.length(0);
  t.box.hi.y = b.box.lo.y + k * b.box.length(1);
  t.reference_diameter_m = b.reference_diameter();
  std::int64_t id = 1;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (std::size_t s = 0; s < b.size(); ++s)
        t.add(id++, b.type[s], b.position[s] + Vec3{i * b.box.length(0), j * b.box.length(1), 0.0}, b.radius[s]);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = PORESIFT_BENCH_DATA_DIR;
  std::string bed_path = data + "/bed.data";
  std::string dump_pattern = data + "/fines_init_R{R}_np1.dump";
  std::vector<double> ratios{6, 7}, thread_counts{1, 2};
  double time_s = 1.0;
  int reps = 3, tile = 1, block = 0;
  double skin_over_D = 0.0, cell_over_D = 0.0;  // the engine defaults unless given
  std::size_t n_release = 0;
  std::uint64_t seed = 1;
  bool synchronized = false, limit_force = false, exact = false, law_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_percolate: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--R") ratios = parse_list(next());
    else if (a == "--threads") thread_counts = parse_list(next());
    else if (a == "--time") time_s = std::atof(next().c_str());
    else if (a == "--reps") reps = std::atoi(next().c_str());
    else if (a == "--bed") bed_path = next();
    else if (a == "--fines-dump") dump_pattern = next();
    else if (a == "--fines") n_release = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--seed") seed = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--tile") tile = std::atoi(next().c_str());
    else if (a == "--block") block = std::atoi(next().c_str());
    else if (a == "--skin" || a == "--cell") {
      const std::string v = next();
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(x > 0.0) || !std::isfinite(x)) {
        std::fprintf(stderr, "bench_percolate: %s needs a positive number (in units of D), got '%s'\n", a.c_str(), v.c_str());
        return 2;
      }
      (a == "--skin" ? skin_over_D : cell_over_D) = x;
    }
    else if (a == "--scheme") synchronized = next() == "synchronized";
    else if (a == "--limit-force") limit_force = true;
    else if (a == "--exact") exact = true;
    else if (a == "--law-only") law_only = true;
    else {
      std::fprintf(stderr, "bench_percolate: unknown option %s (see the file comment)\n", a.c_str());
      return 2;
    }
  }
  if (!std::filesystem::exists(bed_path)) {
    std::fprintf(stderr, "bench_percolate: no bed at %s\n", bed_path.c_str());
    return 1;
  }
  const bed::Bed bed = tiled(io::read_bed(bed_path), tile);
  const double D = bed.reference_diameter();
  double top = 0.0;
  for (std::size_t s = 0; s < bed.size(); ++s) top = std::max(top, bed.position[s].z + bed.radius[s]);
  const auto steps = static_cast<std::size_t>(std::llround(time_s / 5e-6));

  // The cost of one contact-law evaluation for fines of ratio R on this bed's spheres (one core).
  auto law_ns = [&](double R) {
    percolation::EngineConfig cfg;
    cfg.scheme = synchronized ? contact::TangentialScheme::synchronized : contact::TangentialScheme::standard;
    cfg.limit_force = limit_force;
    std::vector<double> t;
    for (int r = 0; r < 5; ++r)
      t.push_back(1e9 * percolation::contact_law_seconds_per_evaluation(cfg, 0.5 * D, 0.5 * D / R, 1024, 4000));
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  if (law_only) {
    std::string out;
    for (const double R : ratios) {
      if (!out.empty()) out += ",";
      char e[256];
      std::snprintf(e, sizeof e, "{\"R\":%g,\"law_ns_per_evaluation\":%.6g}", R, law_ns(R));
      out += e;
    }
    std::printf("{\"benchmark\":\"contact_law\",\"scheme\":\"%s\",\"limit_force\":%s,\"results\":[%s]}\n",
                synchronized ? "synchronized" : "standard", limit_force ? "true" : "false", out.c_str());
    return 0;
  }

  std::string results;
  for (const double R : ratios) {
    const double law_cost_ns = law_ns(R);
    std::vector<percolation::Fine> fines;
    std::string source;
    if (n_release > 0) {
      fines = percolation::release_fines(bed.box, {top, top + 2.0 * D, seed}, std::vector<double>(n_release, 0.5 * D / R));
      source = "release";
    } else {
      std::string path = dump_pattern;
      const auto at = path.find("{R}");
      if (at != std::string::npos) path.replace(at, 3, std::to_string(static_cast<int>(std::lround(R))));
      const bed::Bed fb = io::read_bed(path);
      for (int i = 0; i < tile; ++i)
        for (int j = 0; j < tile; ++j)
          for (std::size_t s = 0; s < fb.size(); ++s)
            fines.push_back({fb.position[s] + Vec3{i * (bed.box.length(0) / tile), j * (bed.box.length(1) / tile), 0.0},
                             fb.radius[s]});
      source = path;
    }
    for (const double threads : thread_counts) {
      std::vector<double> walls;
      double trapped = 0.0, slow = 0.0, depth = 0.0, passed = 0.0;
      percolation::EngineCounters counters;
      for (int r = 0; r < reps; ++r) {
        percolation::EngineConfig cfg;
        cfg.threads = static_cast<int>(threads);
        cfg.scheme = synchronized ? contact::TangentialScheme::synchronized : contact::TangentialScheme::standard;
        cfg.limit_force = limit_force;
        cfg.floor_mode = percolation::FloorMode::wall;  // the deck's fix wall/gran
        if (exact) cfg.rest_window_steps = 0;
        if (block > 0) cfg.block_size = static_cast<std::size_t>(block);
        if (skin_over_D > 0.0) cfg.skin_m = skin_over_D * D;
        if (cell_over_D > 0.0) cfg.cell_m = cell_over_D * D;
        percolation::FinesEngine engine(bed, fines, cfg);
        percolation::PercolationRecorder rec(engine, 0.005);
        const std::size_t chunk = 1000;  // a sample every 5 ms, as `poresift percolate` does
        double wall = 0.0;
        for (std::size_t done = 0; done < steps; done += chunk) {
          const auto t0 = std::chrono::steady_clock::now();
          engine.run(std::min(chunk, steps - done));
          wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          rec.sample(engine.time_s(), engine.fines());
        }
        walls.push_back(wall);
        const auto& last = rec.series().back();
        trapped = last.trapped_fraction;
        passed = last.passed_fraction;
        slow = static_cast<double>(last.slow) / static_cast<double>(engine.size());
        depth = last.mean_depth_over_D;
        counters = engine.counters();
        std::fprintf(stderr, "bench_percolate: R = %g, %g thread(s), rep %d: %.3f s, %.4g fine-steps/s\n", R, threads, r + 1,
                     wall, static_cast<double>(counters.fine_steps) / wall);
      }
      std::vector<double> sorted = walls;
      std::sort(sorted.begin(), sorted.end());
      const double median = sorted[sorted.size() / 2];
      const double rate = static_cast<double>(counters.fine_steps) / median;
      std::string walls_json;
      for (double w : walls) {
        if (!walls_json.empty()) walls_json += ",";
        walls_json += std::to_string(w);
      }
      char entry[2048];
      std::snprintf(entry, sizeof entry,
                    "{\"name\":\"percolate/R%g/threads%g\",\"R\":%g,\"threads\":%g,\"fines\":%zu,\"bed_spheres\":%zu,"
                    "\"steps\":%zu,\"simulated_s\":%g,\"wall_s\":[%s],\"median_wall_s\":%.6g,\"fine_steps\":%llu,"
                    "\"fine_steps_per_second\":%.6g,\"fine_steps_per_second_per_core\":%.6g,\"trapped_fraction\":%.6g,"
                    "\"passed_fraction\":%.6g,\"slow_fraction\":%.6g,\"mean_depth_over_D\":%.6g,\"pair_evaluations\":%llu,"
                    "\"contact_steps\":%llu,\"lookups\":%llu,\"frozen_steps\":%llu,\"law_ns_per_evaluation\":%.6g,"
                    "\"law_limit_s\":%.6g,\"fines_source\":\"%s\"}",
                    R, threads, R, threads, fines.size(), bed.size(), steps, time_s, walls_json.c_str(), median,
                    static_cast<unsigned long long>(counters.fine_steps), rate, rate / threads, trapped, passed, slow, depth,
                    static_cast<unsigned long long>(counters.pair_evaluations),
                    static_cast<unsigned long long>(counters.contact_steps),
                    static_cast<unsigned long long>(counters.rescans), static_cast<unsigned long long>(counters.frozen_steps),
                    law_cost_ns, 1e-9 * law_cost_ns * static_cast<double>(counters.pair_evaluations) / threads,
                    source.c_str());
      if (!results.empty()) results += ",";
      results += entry;
    }
  }
  std::printf("{\"benchmark\":\"percolate\",\"scheme\":\"%s\",\"limit_force\":%s,\"exact\":%s,\"tile\":%d,\"results\":[%s]}\n",
              synchronized ? "synchronized" : "standard", limit_force ? "true" : "false", exact ? "true" : "false", tile,
              results.c_str());
  return 0;
}
