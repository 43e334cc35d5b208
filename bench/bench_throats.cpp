// Speed of the pore-throat analysis, on one core unless --threads says otherwise. Targets (the
// issue): a 15,000-sphere bed in under 0.5 s end to end (read the file, tessellate,
// constrictions, contacts, statistics) and a 1,000,000-sphere bed in under 60 s and under
// 4 GiB (issue 20: 8 s on 2 cores; 10^7 spheres within 16 GiB, --huge-tiles). Reported
// against the floor that no tessellation-based analysis can beat: CGAL's own construction of the
// same triangulation.
//
// Beds: the LIGGGHTS settled bed in tests/data/liggghts/bed.dump (1800 spheres, D = 5 mm, a
// 10D x 10D box periodic in x and y) tiled periodically in x and y, 3 x 3 (16,200 spheres, close
// to the paper's 15,000) and 24 x 24 (1,036,800). The bed was settled with periodic x and y, so
// the tiles join without seams. Without the file, a jittered FCC tile of 7 x 7 x 9 cells stands in
// (the JSON then says "source": "jittered_fcc_fallback"). Tiled beds are written as poresift CSV
// to a temporary folder, so that "end to end" reads a file.
//
// Cases, for each bed: end to end (io::read_bed + study::run_throat_study), and each phase on
// its own: read_bed, tessellate, analyze_throats (tessellate + constrictions), the constriction
// loop alone on a built tessellation, find_contacts, the statistics (what run_throat_study does
// after those), and the floor: CGAL's Regular_triangulation_3 of the same sites (the spheres and
// the periodic images tessellate() made, weights r^2), with and without a vertex index, and plain
// Delaunay_triangulation_3 of the centres. Each case records wall and CPU time (medians are
// reported; CPU time is the steadier on a shared machine) and starts on a cold heap (cold_heap).
// Memory: ru_maxrss of a child process that runs the bed end to end once, so that it is that
// run's alone; the large bed is written, run end to end, and broken down in children of its own.
//
// Why not Google Benchmark's runner (as bench_triad): a case runs for 0.1 s to a minute, the
// repetitions are fixed (5 for the small bed, 1 by default for the large one), and some cases run
// in forked children. The output keeps the one-line shape of one_line_json.hpp ("results":
// [{"name", "real_time_ns", "iterations", counters...}]) and adds, per bed, the breakdown, the
// ratios to the floor and the memory, and the targets. bench/README.md describes every field.
//
// Usage: bench_throats [--quick] [--reps N] [--large-reps N] [--large-tiles N] [--small-tiles N]
//                      [--bed PATH] [--only-e2e] [--table] [--threads N] [--slabs N]
//                      [--memory-limit GiB] [--huge-tiles N]
//   --quick (or PORESIFT_BENCH_QUICK=1): skip the 1M bed.   --only-e2e: the small bed end to
//   end, once, nothing else (for valgrind --tool=callgrind).   --table: a readable table instead
//   of the JSON line.   --threads, --slabs, --memory-limit: as `poresift throats` (issue 20: the
//   parallel and slab-by-slab tessellation).   --huge-tiles N: only the tile repeated N x N
//   (75: 10^7 spheres) in memory, run once in a child, its time and peak RSS.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/bed/contacts.hpp"
#include "poresift/bed/statistics.hpp"
#include "poresift/geometry/facet_constriction.hpp"
#include "poresift/io/bed_csv.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/study/throat_study.hpp"
#include "poresift/throats/analysis.hpp"
#include "poresift/throats/passing.hpp"
#include "poresift/throats/tessellation.hpp"

#ifndef PORESIFT_BENCH_DATA_DIR
#define PORESIFT_BENCH_DATA_DIR "tests/data/liggghts"
#endif

namespace {

namespace fs = std::filesystem;
using namespace poresift;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of this process, all its threads together: on a loaded machine it leaves out the
// time spent waiting for a core, which wall time includes; with --threads 2 it is about twice
// the wall time of a phase that runs on both.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// ---- memory ----------------------------------------------------------------------------------

// A field of /proc/self/status in KiB (VmRSS: now; VmHWM: the peak since the process started or
// since the last reset_peak_rss()). 0 when unreadable.
double status_kib(std::string_view field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with(field) && line.size() > field.size() && line[field.size()] == ':') {
      return std::strtod(line.c_str() + field.size() + 1, nullptr);
    }
  }
  return 0.0;
}

// Linux resets VmHWM to the current RSS on "5" > /proc/self/clear_refs, so that the peak of one
// case can be read on its own. getrusage's ru_maxrss cannot be reset.
bool reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

double maxrss_kib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss);
}

// The machine's 1-minute load average: how noisy the run was.
double load_average() {
  double l[1] = {std::nan("")};
  return getloadavg(l, 1) == 1 ? l[0] : std::nan("");
}

// ---- beds ------------------------------------------------------------------------------------

struct Source {
  bed::Bed tile;
  std::string kind;  // "liggghts" or "jittered_fcc_fallback"
  std::string path;
};

// A stand-in for the LIGGGHTS bed: FCC of 7 x 7 x 9 cells (1764 spheres, D = 5 mm), nearest
// neighbours 1 % apart, jittered by up to 0.3 % of D so that no five centres are cospherical.
bed::Bed jittered_fcc_tile() {
  const double D = 0.005;
  const double a = std::sqrt(2.0) * D * 1.01;
  const int nxy = 7, nz = 9;
  bed::Bed b;
  b.box.lo = {0.0, 0.0, 0.0};
  b.box.hi = {nxy * a, nxy * a, nz * a + D};
  b.box.periodic = {true, true, false};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.003 * D, 0.003 * D);
  const std::array<Vec3, 4> basis{Vec3{0, 0, 0}, Vec3{0.5, 0.5, 0}, Vec3{0.5, 0, 0.5}, Vec3{0, 0.5, 0.5}};
  std::int64_t id = 1;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < nxy; ++j) {
      for (int i = 0; i < nxy; ++i) {
        for (const Vec3& u : basis) {
          const Vec3 p{(i + 0.25 + u.x) * a + jitter(rng), (j + 0.25 + u.y) * a + jitter(rng),
                       0.5 * D + (k + u.z) * a + jitter(rng)};
          b.add(id++, 1, p, 0.5 * D);
        }
      }
    }
  }
  return b;
}

Source load_source(const fs::path& dump) {
  Source s;
  s.path = dump.string();
  std::error_code ec;
  if (fs::exists(dump, ec)) {
    s.tile = io::read_bed(dump);
    s.kind = "liggghts";
  } else {
    s.tile = jittered_fcc_tile();
    s.kind = "jittered_fcc_fallback";
  }
  if (!s.tile.box.periodic[0] || !s.tile.box.periodic[1]) {
    throw std::runtime_error("the source bed must be periodic in x and y to be tiled");
  }
  return s;
}

bed::Bed tile_bed(const bed::Bed& t, int nx, int ny) { return bed::tile_xy(t, nx, ny); }

// ---- the measurements ------------------------------------------------------------------------

// Named samples: times in seconds, counts, memory in KiB. A child process hands them back as
// text, one "name v1 v2 ..." line each.
using Samples = std::map<std::string, std::vector<double>>;

// Hands the heap's free memory back to the system, so that the next case touches fresh pages as
// a new process (the CLI) does. Without it a case that follows a larger one reuses pages that are
// already mapped and looks faster: on this VM first-touch page faults are a large part of a
// tessellation's time (see bench/README.md).
void cold_heap() { malloc_trim(0); }

// Wall and CPU time from construction; record() appends them as KEY and KEY_cpu.
struct Stopwatch {
  Clock::time_point wall = Clock::now();
  double cpu = cpu_seconds();
  void record(Samples& s, const std::string& key) const {
    s[key].push_back(seconds_since(wall));
    s[key + "_cpu"].push_back(cpu_seconds() - cpu);
  }
};

std::string serialize(const Samples& s) {
  std::string out;
  char buf[64];
  for (const auto& [key, values] : s) {
    out += key;
    for (double v : values) {
      std::snprintf(buf, sizeof buf, " %.17g", v);
      out += buf;
    }
    out += '\n';
  }
  return out;
}

Samples deserialize(const std::string& text) {
  Samples s;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key.empty()) continue;
    std::vector<double>& v = s[key];
    std::string tok;
    while (ls >> tok) v.push_back(std::strtod(tok.c_str(), nullptr));
  }
  return s;
}

// End to end, as `poresift throats` runs it: read the file, then the whole study.
// The analysis as the CLI runs it with --threads / --slabs (bench's --threads, --slabs).
throats::AnalysisOptions g_analysis;

Samples measure_end_to_end(const fs::path& path, int reps, int warmups) {
  Samples s;
  study::ThroatStudyOptions options;
  options.analysis = g_analysis;
  s["rss_start_kib"] = {status_kib("VmRSS")};
  for (int r = -warmups; r < reps; ++r) {
    const bool first = r == 0;
    cold_heap();
    if (first) s["peak_reset_ok"] = {reset_peak_rss() ? 1.0 : 0.0};
    const double rss_before = status_kib("VmRSS");
    const Stopwatch watch;
    const bed::Bed bed = io::read_bed(path);
    const study::ThroatStudy st = study::run_throat_study(bed, options);
    Samples run;
    watch.record(run, "end_to_end_s");
    benchmark::DoNotOptimize(st.full_passage_R);
    if (r < 0) continue;
    for (auto& [key, v] : run) s[key].push_back(v.front());
    if (first) {
      s["peak_rss_kib"] = {status_kib("VmHWM")};
      s["peak_delta_kib"] = {status_kib("VmHWM") - rss_before};
      s["spheres"] = {static_cast<double>(bed.size())};
      s["throats"] = {static_cast<double>(st.analysis.throats.size())};
      s["closed_throats"] = {static_cast<double>(st.closed_throats)};
      s["contacts"] = {static_cast<double>(st.n_contacts)};
      s["packing_fraction"] = {st.packing_fraction};
      s["coordination"] = {st.coordination};
      s["full_passage_R"] = {st.full_passage_R};
    }
  }
  return s;
}

// The constriction loop of analyze_throats on a tessellation already built: facet_constriction
// and the two apex clips per facet in the slab (all of them for an infinite slab). Mirrors
// src/throats/analysis.cpp.
double constriction_loop(const throats::Tessellated& tess, double z_lo, double z_hi, std::size_t& n) {
  double sink = 0.0;
  n = 0;
  for (const auto& f : tess.facets) {
    const Sphere& a = tess.site[f.site[0]];
    const Sphere& b = tess.site[f.site[1]];
    const Sphere& c = tess.site[f.site[2]];
    const double zc = (a.center.z + b.center.z + c.center.z) / 3.0;
    if (zc < z_lo || zc > z_hi) continue;
    FacetConstriction k = facet_constriction(a, b, c);
    clip_by_sphere(k, tess.site[f.apex[0]]);
    clip_by_sphere(k, tess.site[f.apex[1]]);
    sink += k.radius;
    ++n;
  }
  return sink;
}

// What run_throat_study does after analyze_throats and find_contacts (src/study/throat_study.cpp):
// packing fraction, coordination, the overlap PDF, P_p on the R grid, configurations.
double statistics_phase(const bed::Bed& bed, const throats::ThroatAnalysis& a, const std::vector<bed::Contact>& contacts) {
  const study::ThroatStudyOptions o;
  const double D = a.reference_diameter_m;
  double sink = bed::packing_fraction(bed, a.z_lo, a.z_hi);
  sink += bed::coordination(bed, contacts, a.z_lo, a.z_hi).mean;
  std::vector<double> overlaps;
  for (const auto& c : contacts) {
    const double z_mid = bed.position[c.i].z + 0.5 * c.branch.z;
    if (z_mid < a.z_lo || z_mid > a.z_hi) continue;
    if (c.overlap_m > 0.0) overlaps.push_back(c.overlap_m / D);
  }
  const double max_overlap = overlaps.empty() ? 0.0 : *std::max_element(overlaps.begin(), overlaps.end());
  sink += bed::histogram(overlaps, o.overlap_pdf_bins, 0.0, std::max(1e-3, max_overlap)).mean;
  const throats::PassingProbability pp(a);
  const std::vector<double> Pp = pp.at(o.R_grid);
  sink += Pp.empty() ? 0.0 : Pp.back();
  sink += pp.R_at(0.999) + static_cast<double>(pp.closed());
  sink += pp.sorted_size_ratios().empty() ? 0.0 : pp.sorted_size_ratios().front();
  sink += throats::configuration_frequencies(a)[0];
  std::size_t in_contact = 0;
  for (const auto& t : a.throats) in_contact += t.in_contact ? 1 : 0;
  return sink + static_cast<double>(in_contact);
}

// ---- the floor: CGAL's construction alone ----------------------------------------------------

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Regular = CGAL::Regular_triangulation_3<K>;
using RegularInfoVb =
    CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K, CGAL::Regular_triangulation_vertex_base_3<K>>;
using RegularInfo = CGAL::Regular_triangulation_3<
    K, CGAL::Triangulation_data_structure_3<RegularInfoVb, CGAL::Regular_triangulation_cell_base_3<K>>>;
using Delaunay = CGAL::Delaunay_triangulation_3<K>;

// Times to construct each triangulation of the tessellation's sites (the bed's spheres and the
// periodic images tessellate() made, with the margin it settled on): weighted points with
// weights r^2 and an index per vertex (what tessellate() builds), the same without the index,
// and plain Delaunay of the centres. Only the construction is timed (not the point vectors, not
// the destruction, which is timed apart for the first).
void cgal_floor(const std::vector<Sphere>& sites, Samples& s, bool first_rep) {
  {
    std::vector<std::pair<K::Weighted_point_3, std::uint32_t>> pts;
    pts.reserve(sites.size());
    for (std::uint32_t i = 0; i < sites.size(); ++i) {
      const Sphere& p = sites[i];
      pts.emplace_back(K::Weighted_point_3(K::Point_3(p.center.x, p.center.y, p.center.z), p.radius * p.radius), i);
    }
    cold_heap();
    Stopwatch watch;
    auto tr = std::make_unique<RegularInfo>(pts.begin(), pts.end());
    watch.record(s, "cgal_regular_info_s");
    if (first_rep) s["cgal_regular_cells"] = {static_cast<double>(tr->number_of_finite_cells())};
    // Its destruction on its own: tessellate() pays it, the floor above does not.
    watch = Stopwatch();
    tr.reset();
    watch.record(s, "cgal_regular_info_destroy_s");
  }
  {
    std::vector<K::Weighted_point_3> pts;
    pts.reserve(sites.size());
    for (const Sphere& p : sites) pts.emplace_back(K::Point_3(p.center.x, p.center.y, p.center.z), p.radius * p.radius);
    cold_heap();
    const Stopwatch watch;
    const Regular tr(pts.begin(), pts.end());
    watch.record(s, "cgal_regular_s");
    benchmark::DoNotOptimize(tr.number_of_vertices());
  }
  {
    std::vector<K::Point_3> pts;
    pts.reserve(sites.size());
    for (const Sphere& p : sites) pts.emplace_back(p.center.x, p.center.y, p.center.z);
    cold_heap();
    const Stopwatch watch;
    const Delaunay tr(pts.begin(), pts.end());
    watch.record(s, "cgal_delaunay_s");
    if (first_rep) s["cgal_delaunay_cells"] = {static_cast<double>(tr.number_of_finite_cells())};
  }
}

// Each phase of the end-to-end run timed on its own, and the floor.
Samples measure_breakdown(const fs::path& path, int reps, bool with_floor) {
  Samples s;
  const throats::AnalysisOptions opt = g_analysis;
  throats::TessellationOptions topt;
  topt.threads = opt.threads;
  for (int r = 0; r < reps; ++r) {
    const bool first_rep = r == 0;
    cold_heap();
    Stopwatch watch;
    const bed::Bed bed = io::read_bed(path);
    watch.record(s, "read_s");

    // The slab as analyze_throats passes it to tessellate (every facet on a periodic z).
    const double D = bed.reference_diameter();
    const double inf = std::numeric_limits<double>::infinity();
    const bool periodic_z = bed.box.periodic[2];
    const double z_lo = periodic_z ? -inf : bed::bed_bottom(bed) + opt.exclude_bottom_D * D;
    const double z_hi = periodic_z ? inf : bed::bed_top(bed) - opt.exclude_top_D * D;
    {
      cold_heap();
      watch = Stopwatch();
      const throats::Tessellated tess = throats::tessellate(bed, opt.tessellation, z_lo, z_hi, topt);
      watch.record(s, "tessellate_s");
      if (first_rep) {
        s["sites"] = {static_cast<double>(tess.site.size())};
        s["facets"] = {static_cast<double>(tess.facets.size())};
        s["cells"] = {static_cast<double>(tess.cells)};
        s["hidden_spheres"] = {static_cast<double>(tess.hidden_spheres)};
        s["ghost_margin_over_D"] = {tess.ghost_margin_m / D};
        s["rebuilds"] = {static_cast<double>(tess.rebuilds)};
      }
      std::size_t n = 0;
      cold_heap();
      watch = Stopwatch();
      benchmark::DoNotOptimize(constriction_loop(tess, z_lo, z_hi, n));
      watch.record(s, "constrictions_loop_s");
      if (with_floor) cgal_floor(tess.site, s, first_rep);
    }
    cold_heap();
    watch = Stopwatch();
    const throats::ThroatAnalysis a = throats::analyze_throats(bed, opt);
    watch.record(s, "analyze_s");
    if (first_rep) s["throats"] = {static_cast<double>(a.throats.size())};
    cold_heap();
    watch = Stopwatch();
    const std::vector<bed::Contact> contacts = bed::find_contacts(bed, opt.contact_tolerance_D * D);
    watch.record(s, "contacts_s");
    cold_heap();
    watch = Stopwatch();
    benchmark::DoNotOptimize(statistics_phase(bed, a, contacts));
    watch.record(s, "statistics_s");
  }
  return s;
}

// Runs f in a forked child, so that its memory is measured alone; the child hands its Samples
// back through a pipe. The child's ru_maxrss (from wait4) includes the parent's RSS at the fork,
// which is why the large bed runs first, while the parent is small.
Samples run_in_child(const std::function<Samples()>& f) {
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fd[0]);
    std::string out;
    int rc = 0;
    try {
      out = serialize(f());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_throats: child: %s\n", e.what());
      out = "child_error 1\n";
      rc = 1;
    }
    for (std::size_t done = 0; done < out.size();) {
      const ssize_t w = write(fd[1], out.data() + done, out.size() - done);
      if (w <= 0) break;
      done += static_cast<std::size_t>(w);
    }
    close(fd[1]);
    _exit(rc);
  }
  close(fd[1]);
  std::string text;
  char buf[4096];
  for (ssize_t got; (got = read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(got));
  close(fd[0]);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  Samples s = deserialize(text);
  s["child_maxrss_kib"] = {static_cast<double>(ru.ru_maxrss)};
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) s["child_error"] = {1.0};
  return s;
}

// ---- output ----------------------------------------------------------------------------------

// Whole numbers (counts) in full, others to 6 significant digits; NaN and inf as null.
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.6g", v);
  }
  return buf;
}

class JsonObject {
 public:
  JsonObject& add(std::string_view key, double v) { return raw(key, num(v)); }
  JsonObject& add(std::string_view key, std::string_view v) { return raw(key, "\"" + std::string(v) + "\""); }
  JsonObject& flag(std::string_view key, bool v) { return raw(key, v ? "true" : "false"); }
  JsonObject& raw(std::string_view key, const std::string& json) {
    body_ += (body_.empty() ? "\"" : ",\"") + std::string(key) + "\":" + json;
    return *this;
  }
  std::string str() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

std::string json_array(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + items[i];
  return out + "]";
}

double first(const Samples& s, const std::string& key) {
  const auto it = s.find(key);
  return it == s.end() || it->second.empty() ? std::nan("") : it->second.front();
}
double med(const Samples& s, const std::string& key) {
  const auto it = s.find(key);
  return it == s.end() ? std::nan("") : median(it->second);
}
double mib(double kib) { return kib / 1024.0; }

struct SizeReport {
  std::string label;  // the sphere count
  Samples e2e, parts;
  double child_maxrss_kib = std::nan("");  // ru_maxrss of a child that ran end to end once
};

// The cases, in the order they are reported: name, the Samples they are in, their key.
struct Case {
  const char* name;
  bool end_to_end;
  const char* key;
};
constexpr std::array<Case, 11> kCases{{{"end_to_end", true, "end_to_end_s"},
                                       {"read_bed", false, "read_s"},
                                       {"tessellate", false, "tessellate_s"},
                                       {"analyze_throats", false, "analyze_s"},
                                       {"constrictions_loop", false, "constrictions_loop_s"},
                                       {"find_contacts", false, "contacts_s"},
                                       {"statistics", false, "statistics_s"},
                                       {"cgal_regular_with_info", false, "cgal_regular_info_s"},
                                       {"cgal_regular_with_info_destroy", false, "cgal_regular_info_destroy_s"},
                                       {"cgal_regular", false, "cgal_regular_s"},
                                       {"cgal_delaunay", false, "cgal_delaunay_s"}}};

// One entry per case, in the shape of one_line_json.hpp, plus CPU time.
void add_results(const SizeReport& r, std::vector<std::string>& results) {
  const double throats = first(r.e2e, "throats");
  for (const Case& c : kCases) {
    const Samples& s = c.end_to_end ? r.e2e : r.parts;
    const auto it = s.find(c.key);
    if (it == s.end() || it->second.empty()) continue;
    const double t = median(it->second);
    const double cpu = med(s, std::string(c.key) + "_cpu");
    JsonObject o;
    o.add("name", std::string(c.name) + "/" + r.label)
        .add("real_time_ns", t * 1e9)
        .add("cpu_time_ns", cpu * 1e9)
        .add("iterations", static_cast<double>(it->second.size()))
        .add("min_real_time_ns", *std::min_element(it->second.begin(), it->second.end()) * 1e9)
        .add("max_real_time_ns", *std::max_element(it->second.begin(), it->second.end()) * 1e9)
        .add("throats_per_second", throats / t)
        .add("throats_per_cpu_second", throats / cpu);
    results.push_back(o.str());
  }
}

// Medians in seconds of each phase of the end-to-end run; suffix "" for wall time, "_cpu" for CPU.
std::string breakdown(const SizeReport& r, const std::string& suffix) {
  const Samples& p = r.parts;
  const double read = med(p, "read_s" + suffix), tess = med(p, "tessellate_s" + suffix);
  const double analyze = med(p, "analyze_s" + suffix), contacts = med(p, "contacts_s" + suffix);
  const double stats = med(p, "statistics_s" + suffix);
  return JsonObject()
      .add("read_s", read)
      .add("tessellate_s", tess)
      .add("constrictions_s", med(p, "constrictions_loop_s" + suffix))
      // The rest of analyze_throats (the Throat records, contact flags) is this minus the above;
      // a difference of two noisy times, negative at times when there is one repetition.
      .add("analyze_minus_tessellate_s", analyze - tess)
      .add("contacts_s", contacts)
      .add("statistics_s", stats)
      .add("sum_s", read + analyze + contacts + stats)
      .add("end_to_end_s", med(r.e2e, "end_to_end_s" + suffix))
      .str();
}

std::string size_detail(const SizeReport& r) {
  const Samples& p = r.parts;
  JsonObject bed;
  bed.add("spheres", first(r.e2e, "spheres"))
      .add("sites_with_images", first(p, "sites"))
      .add("ghost_margin_over_D", first(p, "ghost_margin_over_D"))
      .add("rebuilds", first(p, "rebuilds"))
      .add("cells", first(p, "cells"))
      .add("interior_facets", first(p, "facets"))
      .add("throats", first(r.e2e, "throats"))
      .add("closed_throats", first(r.e2e, "closed_throats"))
      .add("contacts_in_slab", first(r.e2e, "contacts"))
      .add("packing_fraction", first(r.e2e, "packing_fraction"))
      .add("coordination", first(r.e2e, "coordination"));
  JsonObject ratios;  // of CPU-time medians, the steadier on a loaded machine
  const double floor = med(p, "cgal_regular_s_cpu"), floor_info = med(p, "cgal_regular_info_s_cpu");
  ratios.add("analyze_over_cgal_regular", med(p, "analyze_s_cpu") / floor)
      .add("end_to_end_over_cgal_regular", med(r.e2e, "end_to_end_s_cpu") / floor)
      .add("tessellate_over_cgal_regular_with_info", med(p, "tessellate_s_cpu") / floor_info)
      .add("cgal_regular_with_info_over_regular", floor_info / floor)
      .add("cgal_regular_over_delaunay", floor / med(p, "cgal_delaunay_s_cpu"));
  JsonObject memory;  // MiB
  memory.add("end_to_end_child_ru_maxrss_mib", mib(r.child_maxrss_kib))
      .add("end_to_end_vm_hwm_mib", mib(first(r.e2e, "peak_rss_kib")))
      .add("end_to_end_rss_growth_mib", mib(first(r.e2e, "peak_delta_kib")));
  return JsonObject()
      .raw("bed", bed.str())
      .raw("breakdown_wall", breakdown(r, ""))
      .raw("breakdown_cpu", breakdown(r, "_cpu"))
      .raw("ratios_cpu", ratios.str())
      .raw("memory", memory.str())
      .str();
}

void print_table(const std::vector<SizeReport>& reports) {
  for (const auto& r : reports) {
    const double throats = first(r.e2e, "throats");
    std::printf("%s spheres, %.0f throats: median wall s, median CPU s, throats per wall s\n", r.label.c_str(), throats);
    for (const Case& c : kCases) {
      const Samples& s = c.end_to_end ? r.e2e : r.parts;
      const double t = med(s, c.key);
      if (std::isfinite(t)) {
        std::printf("  %-31s %9.4f %9.4f %10.3g\n", c.name, t, med(s, std::string(c.key) + "_cpu"), throats / t);
      }
    }
    std::printf("  peak RSS end to end (ru_maxrss of a child) %.1f MiB\n", mib(r.child_maxrss_kib));
  }
}

// The 10^7-sphere case: the tile repeated in memory (no file: a CSV of 10^7 spheres is 1 GB to
// write and parse, and the file reader is not what is measured), then run_throat_study with the
// slabs or memory limit given, in a child of its own for its peak RSS. One run: minutes.
Samples measure_huge(const bed::Bed& tile, int tiles) {
  Samples s;
  study::ThroatStudyOptions options;
  options.analysis = g_analysis;
  const Stopwatch build;
  const bed::Bed bed = bed::tile_xy(tile, tiles, tiles);
  build.record(s, "tile_s");
  const Stopwatch watch;
  const study::ThroatStudy st = study::run_throat_study(bed, options);
  watch.record(s, "study_s");
  s["spheres"] = {static_cast<double>(bed.size())};
  s["throats"] = {static_cast<double>(st.analysis.throats.size())};
  s["slabs"] = {static_cast<double>(st.analysis.slabs)};
  s["ghost_margin_over_D"] = {st.analysis.ghost_margin_m / bed.reference_diameter()};
  s["full_passage_R"] = {st.full_passage_R};
  s["R_at_Pp_0999"] = {st.R_at_Pp_0999};
  s["packing_fraction"] = {st.packing_fraction};
  s["peak_rss_kib"] = {status_kib("VmHWM")};
  return s;
}

struct Args {
  bool quick = false, only_e2e = false, table = false;
  int reps = 5, large_reps = 1, large_tiles = 24, small_tiles = 3;
  int threads = 1, slabs = 1, huge_tiles = 0;
  double memory_limit_gib = 0.0;
  std::string bed = std::string(PORESIFT_BENCH_DATA_DIR) + "/bed.dump";
};

Args parse_args(int argc, char** argv) {
  Args a;
  if (const char* q = std::getenv("PORESIFT_BENCH_QUICK"); q && *q && std::strcmp(q, "0") != 0) a.quick = true;
  for (int i = 1; i < argc; ++i) {
    const std::string_view s = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + std::string(s));
      return argv[++i];
    };
    if (s == "--quick") a.quick = true;
    else if (s == "--only-e2e") a.only_e2e = true;
    else if (s == "--table") a.table = true;
    else if (s == "--reps") a.reps = std::max(1, std::stoi(value()));
    else if (s == "--large-reps") a.large_reps = std::max(1, std::stoi(value()));
    else if (s == "--large-tiles") a.large_tiles = std::max(1, std::stoi(value()));
    else if (s == "--small-tiles") a.small_tiles = std::max(1, std::stoi(value()));
    else if (s == "--bed") a.bed = value();
    else if (s == "--threads") a.threads = std::max(0, std::stoi(value()));
    else if (s == "--slabs") a.slabs = std::max(1, std::stoi(value()));
    else if (s == "--memory-limit") a.memory_limit_gib = std::stod(value());
    else if (s == "--huge-tiles") a.huge_tiles = std::max(1, std::stoi(value()));
    else throw std::runtime_error("unknown argument " + std::string(s));
  }
  return a;
}

bool failed(const Samples& s) { return s.count("child_error") > 0; }

int run_benchmarks(int argc, char** argv) {
  const Args args = parse_args(argc, argv);
  g_analysis.threads = args.threads;
  g_analysis.slabs = args.slabs;
  g_analysis.memory_limit_gib = args.memory_limit_gib;
  const Source src = load_source(args.bed);
  if (args.huge_tiles > 0) {
    const Samples h = run_in_child([&] { return measure_huge(src.tile, args.huge_tiles); });
    if (failed(h)) return 1;
    std::printf("%s\n", JsonObject()
                            .add("benchmark", "throats_huge")
                            .add("threads", static_cast<double>(args.threads))
                            .add("slabs_requested", static_cast<double>(args.slabs))
                            .add("memory_limit_gib", args.memory_limit_gib)
                            .add("tiles", static_cast<double>(args.huge_tiles))
                            .add("spheres", first(h, "spheres"))
                            .add("throats", first(h, "throats"))
                            .add("slabs", first(h, "slabs"))
                            .add("ghost_margin_over_D", first(h, "ghost_margin_over_D"))
                            .add("tile_s", first(h, "tile_s"))
                            .add("study_s", first(h, "study_s"))
                            .add("study_cpu_s", first(h, "study_s_cpu"))
                            .add("child_ru_maxrss_gib", first(h, "child_maxrss_kib") / (1024.0 * 1024.0))
                            .add("full_passage_R", first(h, "full_passage_R"))
                            .add("R_at_Pp_0999", first(h, "R_at_Pp_0999"))
                            .add("packing_fraction", first(h, "packing_fraction"))
                            .add("load_average_1min", load_average())
                            .str()
                            .c_str());
    return 0;
  }
  const fs::path dir = fs::temp_directory_path() / ("poresift_bench_throats_" + std::to_string(getpid()));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  const fs::path small_path = dir / "small.csv";
  const bed::Bed small_bed = tile_bed(src.tile, args.small_tiles, args.small_tiles);
  io::write_bed_csv(small_path, small_bed);

  if (args.only_e2e) {
    const Samples s = measure_end_to_end(small_path, 1, 0);
    std::printf("%s\n", JsonObject()
                            .add("benchmark", "throats_end_to_end_once")
                            .add("spheres", first(s, "spheres"))
                            .add("throats", first(s, "throats"))
                            .add("end_to_end_s", first(s, "end_to_end_s"))
                            .add("end_to_end_cpu_s", first(s, "end_to_end_s_cpu"))
                            .str()
                            .c_str());
    return 0;
  }

  // Children first, while this process is still small (see run_in_child): the small bed's
  // memory, then the large bed, which is written, run end to end and broken down in three
  // children of its own.
  SizeReport small;
  small.label = std::to_string(small_bed.size());
  bool child_failed = false;
  {
    const Samples m = run_in_child([&] { return measure_end_to_end(small_path, 1, 0); });
    small.child_maxrss_kib = first(m, "child_maxrss_kib");
    child_failed = child_failed || failed(m);
  }
  std::vector<SizeReport> reports;
  if (!args.quick) {
    const fs::path path = dir / "large.csv";
    SizeReport r;
    r.label = std::to_string(src.tile.size() * static_cast<std::size_t>(args.large_tiles * args.large_tiles));
    const Samples w = run_in_child([&] {
      io::write_bed_csv(path, tile_bed(src.tile, args.large_tiles, args.large_tiles));
      return Samples{};
    });
    r.e2e = run_in_child([&] { return measure_end_to_end(path, args.large_reps, 0); });
    r.child_maxrss_kib = first(r.e2e, "child_maxrss_kib");
    r.parts = run_in_child([&] { return measure_breakdown(path, args.large_reps, true); });
    child_failed = child_failed || failed(w) || failed(r.e2e) || failed(r.parts);
    std::error_code ec;
    fs::remove(path, ec);
    reports.push_back(std::move(r));
  }
  small.e2e = measure_end_to_end(small_path, args.reps, 1);
  small.parts = measure_breakdown(small_path, args.reps, true);
  reports.insert(reports.begin(), std::move(small));

  if (args.table) {
    print_table(reports);
    return child_failed ? 1 : 0;
  }

  std::vector<std::string> results;
  JsonObject sizes;
  for (const auto& r : reports) {
    add_results(r, results);
    sizes.raw(r.label, size_detail(r));
  }
  JsonObject targets;
  const double small_e2e = med(reports.front().e2e, "end_to_end_s");
  targets.add("small_end_to_end_target_s", 0.5).add("small_end_to_end_s", small_e2e).flag("small_end_to_end_met", small_e2e < 0.5);
  if (reports.size() > 1) {
    const SizeReport& large = reports.back();
    const double large_e2e = med(large.e2e, "end_to_end_s");
    const double peak_gib = large.child_maxrss_kib / (1024.0 * 1024.0);
    targets.add("large_end_to_end_target_s", 60.0)
        .add("large_end_to_end_s", large_e2e)
        .flag("large_end_to_end_met", large_e2e < 60.0)
        .add("large_peak_rss_target_gib", 4.0)
        .add("large_peak_rss_gib", peak_gib)
        .flag("large_peak_rss_met", peak_gib < 4.0);
  }
  JsonObject source;
  source.add("kind", src.kind)
      .add("path", src.path)
      .add("spheres_per_tile", static_cast<double>(src.tile.size()))
      .add("small_tiles", static_cast<double>(args.small_tiles))
      .add("large_tiles", args.quick ? 0.0 : static_cast<double>(args.large_tiles));
  // glibc.malloc.hugetlb=1 (transparent huge pages for malloc) changes the large bed's times.
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  JsonObject out;
  out.add("benchmark", "throats")
      .add("threads", static_cast<double>(args.threads))
      .add("slabs", static_cast<double>(args.slabs))
      .raw("source", source.str())
      .flag("quick", args.quick)
      .add("cores_online", static_cast<double>(sysconf(_SC_NPROCESSORS_ONLN)))
      .add("load_average_1min", load_average())
      .add("glibc_tunables", tunables ? tunables : "")
      .raw("results", json_array(results))
      .raw("sizes", sizes.str())
      .raw("targets", targets.str())
      .add("process_ru_maxrss_mib", mib(maxrss_kib()));
  if (child_failed) out.flag("child_error", true);
  std::printf("%s\n", out.str().c_str());
  return child_failed ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_benchmarks(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_throats: %s\n", e.what());
    return 1;
  }
}
