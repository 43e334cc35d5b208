// The library's long runs as Python objects: percolation::PercolationRun, study::BedRecipeRun,
// packing::SceneRun and reproduce::ReproduceRun. Each is built from the options the CLI command
// takes (the same names, without the dashes), runs through drive() (GIL released, progress,
// Ctrl-C -> a stop at the end of a step), checkpoints and restores through io, and hands its result
// out as numpy arrays; its files are io's writers'. The flows (resume, checkpoint on interrupt,
// write the outputs) are python/poresift/__init__.py's, as they are the CLI's in apps/.
#include <chrono>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "common.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/bed_output.hpp"
#include "poresift/io/paper_plan.hpp"
#include "poresift/io/percolation_output.hpp"
#include "poresift/io/scene_output.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/packing/scene_run.hpp"
#include "poresift/percolation/run.hpp"
#include "poresift/reproduce/reproduce.hpp"
#include "poresift/study/bed_recipe_run.hpp"

namespace poresift::python {
namespace {

const char* outcome_name(run::Outcome o) { return o == run::Outcome::finished ? "finished" : "stopped"; }

template <class T, class F>
py::array_t<T> column(std::size_t n, F&& f) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = f(i);
  return to_numpy(std::move(v));
}

py::dict fines_dict(const std::vector<percolation::FineState>& fines) {
  const std::size_t n = fines.size();
  std::vector<Vec3> x(n), v(n), w(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = fines[i].position_m;
    v[i] = fines[i].velocity_m_s;
    w[i] = fines[i].angular_velocity_rad_s;
  }
  py::dict d;
  d["position"] = to_numpy(std::move(x));
  d["velocity"] = to_numpy(std::move(v));
  d["angular_velocity"] = to_numpy(std::move(w));
  d["radius"] = column<double>(n, [&](std::size_t i) { return fines[i].radius_m; });
  d["status"] = column<std::uint8_t>(n, [&](std::size_t i) { return static_cast<std::uint8_t>(fines[i].status); });
  d["contacts"] = column<std::uint32_t>(n, [&](std::size_t i) { return fines[i].contacts; });
  d["passes"] = column<std::uint32_t>(n, [&](std::size_t i) { return fines[i].passes; });
  d["entry_step"] = column<std::int64_t>(n, [&](std::size_t i) { return fines[i].entry_step; });
  d["first_exit_step"] = column<std::int64_t>(n, [&](std::size_t i) { return fines[i].first_exit_step; });
  return d;
}

py::dict fit_dict(const percolation::DistributionFit& f) {
  py::dict d;
  d["n"] = f.n;
  d["mu"] = f.mu;
  d["sigma"] = f.sigma;
  d["ks"] = f.ks;
  d["log_likelihood"] = f.log_likelihood;
  return d;
}

py::dict depth_dict(const percolation::DepthDistribution& dd) {
  py::dict d;
  d["time_s"] = dd.time_s;
  d["bin_over_D"] = dd.bin_over_D;
  d["bin_lo_over_D"] = to_numpy(std::vector<double>(dd.bin_lo_over_D));
  d["count"] = column<std::uint64_t>(dd.count.size(), [&](std::size_t i) { return dd.count[i]; });
  d["present"] = dd.present;
  d["below_surface"] = dd.below_surface;
  d["normal"] = fit_dict(dd.normal);
  d["log_normal"] = fit_dict(dd.log_normal);
  d["preferred"] = std::string(dd.preferred);
  return d;
}

py::dict series_dict(const std::vector<percolation::PopulationSample>& s) {
  const std::size_t n = s.size();
  py::dict d;
  d["time_s"] = column<double>(n, [&](std::size_t i) { return s[i].time_s; });
  d["trapped"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].trapped; });
  d["passed"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].passed; });
  d["in_bed"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].in_bed; });
  d["above"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].above; });
  d["at_rest"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].at_rest; });
  d["slow"] = column<std::uint64_t>(n, [&](std::size_t i) { return s[i].slow; });
  d["trapped_fraction"] = column<double>(n, [&](std::size_t i) { return s[i].trapped_fraction; });
  d["passed_fraction"] = column<double>(n, [&](std::size_t i) { return s[i].passed_fraction; });
  d["mean_depth_over_D"] = column<double>(n, [&](std::size_t i) { return s[i].mean_depth_over_D; });
  return d;
}

py::dict percolation_result(const percolation::PercolationResult& r) {
  py::dict d;
  d["R"] = r.R;
  d["n_fines"] = r.n_fines;
  d["bed_spheres"] = r.bed_spheres;
  d["reference_diameter_m"] = r.reference_diameter_m;
  d["free_surface_z_m"] = r.free_surface_z_m;
  d["floor_z_m"] = r.floor_z_m;
  d["steps"] = r.steps;
  d["time_s"] = r.time_s;
  d["series"] = series_dict(r.series);
  d["fines"] = fines_dict(r.fines);
  d["depth"] = depth_dict(r.depth);
  py::list snaps;
  for (const auto& s : r.snapshots) {
    py::dict sd;
    sd["time_s"] = s.time_s;
    sd["fines"] = fines_dict(s.fines);
    sd["trapped"] = to_numpy(std::vector<std::uint8_t>(s.trapped)).attr("astype")("bool");
    sd["depth"] = depth_dict(s.depth);
    snaps.append(sd);
  }
  d["snapshots"] = snaps;
  d["wall_time_s"] = r.wall_time_s;
  d["fine_steps"] = r.fine_steps;
  return d;
}

percolation::PercolationRun make_percolation(const bed::Bed& b, double R, std::size_t fines, double time, std::uint64_t seed,
                                             double layer, const std::string& floor, const std::string& scheme, double dt,
                                             std::optional<bed::Bed> fines_from, const std::string& distribution, double width,
                                             std::optional<std::vector<double>> snapshots, double sample_interval,
                                             double trap_window, double trap_displacement, bool exact, bool limit_force,
                                             int threads, std::string bed_label, std::string fines_label,
                                             std::optional<double> bed_youngs, std::optional<double> bed_poisson) {
  percolation::PercolationConfig c;
  c.R = R;
  c.n_fines = fines;
  c.sizes = enum_value(percolation::kFineSizesNames, distribution, "fine_distribution");
  c.size_width = width;
  c.time_s = time;
  c.seed = seed;
  c.release_layer_over_D = layer;
  c.floor = enum_value(percolation::kFloorModeNames, floor, "floor");
  c.scheme = enum_value(contact::kTangentialSchemeNames, scheme, "scheme");
  c.dt_s = dt;
  c.exact = exact;
  c.limit_force = limit_force;
  // As `poresift percolate --bed-youngs --bed-poisson` checks them: E > 0 finite, 0 <= nu < 0.5.
  if (bed_youngs && !(*bed_youngs > 0.0 && std::isfinite(*bed_youngs)))
    raise_input_error(fmt::format("bed_youngs: {} must be positive and finite", *bed_youngs));
  if (bed_poisson && !(*bed_poisson >= 0.0 && *bed_poisson < 0.5))
    raise_input_error(fmt::format("bed_poisson: {} is outside the allowed interval [0, 0.5)", *bed_poisson));
  c.bed_material = percolation::bed_material_from(c.fine_material, bed_youngs, bed_poisson);
  c.threads = threads;
  c.sample_interval_s = sample_interval;
  c.trapping = {trap_window, trap_displacement};
  c.bed_source = std::move(bed_label);
  c.fines_source = std::move(fines_label);
  if (snapshots) c.snapshot_times_s = *snapshots;
  if (c.sizes != percolation::FineSizes::monodisperse && !(width > 0.0))
    raise_input_error("fine_width must be > 0 with a fine_distribution other than monodisperse");
  if (fines_from) {
    if (fines_from->size() == 0) raise_input_error("fines_from: the bed has no spheres");
    for (std::size_t i = 0; i < fines_from->size(); ++i) {
      percolation::Fine f;
      f.position_m = fines_from->position[i];
      f.radius_m = fines_from->radius[i];
      if (!fines_from->velocity.empty()) f.velocity_m_s = fines_from->velocity[i];
      c.fines.push_back(f);
    }
  } else if (!(R > 0.0)) {
    raise_input_error("R is required (or fines_from)");
  }
  refusing("bed", [&] { percolation::check_bed(b); });
  if (!c.snapshot_times_s.empty()) refusing("snapshots", [&] { (void)percolation::snapshot_times(c); });
  py::gil_scoped_release no_gil;  // draws the fines and builds the engine's index
  return percolation::PercolationRun(b, std::move(c));
}

void bind_percolation(py::module_& m) {
  py::class_<percolation::PercolationCheckpoint>(m, "PercolationCheckpoint",
                                                 "Where a stopped percolation run is (PercolationRun.checkpoint())")
      .def_property_readonly("step", [](const percolation::PercolationCheckpoint& c) { return c.step; });
  py::class_<percolation::PercolationRun>(m, "PercolationRun", "Fines percolating through a frozen bed (poresift percolate).")
      .def(py::init(&make_percolation), py::arg("bed"), py::arg("R") = 0.0, py::arg("fines") = 5000, py::arg("time") = 1.5,
           py::arg("seed") = 1, py::arg("layer") = 2.0, py::arg("floor") = "remove", py::arg("scheme") = "synchronized",
           py::arg("dt") = 5e-6, py::arg("fines_from") = py::none(), py::arg("fine_distribution") = "monodisperse",
           py::arg("fine_width") = 0.0, py::arg("snapshots") = py::none(), py::arg("sample_interval") = 0.005,
           py::arg("trap_window") = 0.05, py::arg("trap_displacement") = 0.01, py::arg("exact") = false,
           py::arg("limit_force") = true, py::arg("threads") = 0, py::arg("bed_label") = "", py::arg("fines_label") = "",
           py::arg("bed_youngs") = py::none(), py::arg("bed_poisson") = py::none())
      .def(
          "run",
          [](percolation::PercolationRun& r, py::object progress) {
            return outcome_name(drive([&](const run::ProgressCallback& p, const run::StopToken& s) { return r.run(p, s); }, progress));
          },
          py::arg("progress") = py::none())
      .def_property_readonly("finished", &percolation::PercolationRun::finished)
      .def("checkpoint", &percolation::PercolationRun::checkpoint)
      .def("restore", [](percolation::PercolationRun& r, const percolation::PercolationCheckpoint& c) {
        refusing("resume", [&] { r.restore(c); });
      })
      .def("read_checkpoint",
           [](percolation::PercolationRun& r, const std::filesystem::path& path) {
             refusing("resume", [&] { r.restore(io::read_percolation_checkpoint(path, r)); });
           })
      .def("write_checkpoint", [](const percolation::PercolationRun& r, const std::filesystem::path& dir) {
        py::gil_scoped_release no_gil;
        std::filesystem::create_directories(dir);
        io::write_percolation_checkpoint(dir, r);
        const percolation::PercolationResult res = r.result();
        for (const auto& s : res.snapshots) io::write_percolation_snapshot(dir, res, s, true);
      })
      .def(
          "write",
          [](const percolation::PercolationRun& r, const std::filesystem::path& dir, bool vtk, std::string out_label) {
            py::gil_scoped_release no_gil;
            std::filesystem::create_directories(dir);
            io::write_percolation_outputs(dir, r, {vtk, std::move(out_label)});
          },
          py::arg("out"), py::arg("vtk") = true, py::arg("out_label") = "")
      .def(
          "summary_json",
          [](const percolation::PercolationRun& r, std::string_view out_label) {
            return io::percolation_summary_json(r.config(), r.result(), out_label, -1);
          },
          py::arg("out_label") = "")
      .def("result", [](const percolation::PercolationRun& r) { return percolation_result(r.result()); });
  // bench/bench_python_overhead.py: the run built and run from C++ alone, timed in C++, on a thread
  // of its own as drive() runs it (so both sides start their own OpenMP team: two teams alive in
  // one process, the caller's and drive()'s, would spin against each other on a 2-core machine).
  m.def("_cpp_percolation_wall", [](const bed::Bed& b, double R, std::size_t fines, double time, std::uint64_t seed, int threads) {
    py::gil_scoped_release no_gil;
    std::pair<double, double> wall_cpu;
    std::thread worker([&] {
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      percolation::PercolationConfig c;
      c.R = R;
      c.n_fines = fines;
      c.time_s = time;
      c.seed = seed;
      c.threads = threads;
      percolation::PercolationRun run(b, c);
      run.run();
      const percolation::PercolationResult r = run.result();
      (void)r;  // the result, as the Python call makes it
      // (wall, CPU of the process): the CPU time is the steadier on a shared machine.
      wall_cpu = {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
    });
    worker.join();
    return wall_cpu;
  });
  m.attr("FINE_STATUS") = py::make_tuple("moving", "frozen", "passed", "resting");
}


// ---- beds: study::BedRecipeRun from a recipe file, as `poresift bed` sets it up ----

// The recipe with the overrides, or, resuming, with the checkpoint's particles and seed (which the
// overrides must then agree with), the LS packing it compresses, and the run, restored.
struct BedRunHolder {
  std::optional<study::BedRecipeRun> run;
  std::filesystem::path recipe_path;
};

BedRunHolder open_bed_run(const std::filesystem::path& path, std::optional<std::size_t> particles,
                          std::optional<std::uint64_t> seed, int threads, std::optional<std::filesystem::path> resume) {
  if (!std::filesystem::exists(path)) raise_input_error(fmt::format("recipe: no such file '{}'", path.string()));
  packing::BedRecipe recipe = io::read_bed_config(path);
  std::optional<packing::ProtocolCheckpoint> checkpoint;
  if (resume) {
    checkpoint = refusing("resume", [&] { return io::read_bed_checkpoint(*resume, recipe); });
    if (particles && *particles != checkpoint->n_particles)
      raise_input_error(fmt::format("particles {} differs from the checkpoint's {}", *particles, checkpoint->n_particles));
    if (seed && *seed != checkpoint->seed)
      raise_input_error(fmt::format("seed {} differs from the checkpoint's {}", *seed, checkpoint->seed));
    packing::continue_from(recipe, *checkpoint);
  } else {
    if (particles) {
      if (*particles < 2) raise_input_error("particles must be >= 2");
      packing::set_particles(recipe, *particles);
    }
    if (seed) packing::set_seed(recipe, *seed);
  }
  recipe.settling.threads = recipe.compression.threads = threads;
  std::optional<bed::Bed> packing = refusing("compression.packing", [&] { return io::read_recipe_packing(recipe); });
  BedRunHolder h;
  h.recipe_path = path;
  h.run.emplace(refusing("recipe", [&] { return study::BedRecipeRun(std::move(recipe), std::move(packing)); }));
  if (checkpoint) h.run->restore(std::move(*checkpoint));
  return h;
}

void bind_beds_runs(py::module_& m) {
  py::class_<BedRunHolder>(m, "BedRecipeRun", "A bed made by a recipe (poresift bed --config RECIPE).")
      .def(py::init(&open_bed_run), py::arg("recipe"), py::arg("particles") = py::none(), py::arg("seed") = py::none(),
           py::arg("threads") = 0, py::arg("resume") = py::none())
      .def(
          "run",
          [](BedRunHolder& h, py::object progress) {
            return outcome_name(
                drive([&](const run::ProgressCallback& p, const run::StopToken& s) { return h.run->run(p, s); }, progress));
          },
          py::arg("progress") = py::none())
      .def_property_readonly("finished", [](const BedRunHolder& h) { return h.run->finished(); })
      .def_property_readonly("stage", [](const BedRunHolder& h) { return h.run->checkpoint().stage + 1; })
      .def("write_checkpoint",
           [](const BedRunHolder& h, const std::filesystem::path& dir) {
             py::gil_scoped_release no_gil;
             std::filesystem::create_directories(dir);
             io::write_bed_checkpoint(dir, *h.run);
           })
      .def(
          "write",
          [](const BedRunHolder& h, const std::filesystem::path& dir, std::string out_label) {
            py::gil_scoped_release no_gil;
            std::filesystem::create_directories(dir);
            io::remove_bed_checkpoint(dir);
            io::write_bed_outputs(dir, *h.run, {h.recipe_path.string(), std::move(out_label)});
          },
          py::arg("out"), py::arg("out_label") = "")
      .def(
          "summary_json",
          [](const BedRunHolder& h, std::string out_label) {
            return io::bed_summary_json(*h.run, {h.recipe_path.string(), std::move(out_label)}, -1);
          },
          py::arg("out_label") = "")
      .def("bed", [](const BedRunHolder& h) { return h.run->result().protocol.bed; })
      .def("overlaps", [](const BedRunHolder& h) { return to_numpy(std::vector<double>(h.run->result().overlaps_over_D)); });
}

// ---- DEM scenes: packing::SceneRun from a scene file, as `poresift dem` sets it up ----

struct SceneRunHolder {
  std::optional<packing::SceneRun> run;
  bool resumed = false;
};

SceneRunHolder open_scene_run(const std::filesystem::path& path, std::optional<std::size_t> steps, std::optional<double> time,
                              int threads, std::optional<std::filesystem::path> resume) {
  if (!std::filesystem::exists(path)) raise_input_error(fmt::format("scene: no such file '{}'", path.string()));
  if (steps && time) raise_input_error("steps and time exclude each other");
  packing::SceneConfig scene = io::read_scene_toml(path);
  if (steps) scene.steps = *steps;
  if (time) {
    if (!(*time >= 0.0) || !std::isfinite(*time)) raise_input_error("time: expected a finite time >= 0 s");
    scene.steps = static_cast<std::size_t>(std::llround(*time / scene.config.dt_s));
  }
  scene.config.threads = threads;
  SceneRunHolder h;
  try {
    h.run.emplace(std::move(scene));
  } catch (const std::invalid_argument& e) {  // what only the engine sees: as the CLI, at the file
    raise_input_error(io::InputError(path, 0, e.what()), "");
  }
  if (resume) {
    refusing("resume", [&] { h.run->restore(io::read_scene_checkpoint(*resume, *h.run)); });
    h.resumed = true;
  }
  return h;
}

py::dict scene_result(const packing::SceneRun& r) {
  const packing::SceneResult res = r.result();
  py::dict d;
  d["particles"] = res.particles;
  d["step"] = res.step;
  d["simulated_time_s"] = res.simulated_time_s;
  d["wall_time_s"] = res.wall_time_s;
  py::dict series;
  for (std::size_t c = 0; c < res.series_columns.size(); ++c)
    series[py::str(res.series_columns[c])] = column<double>(res.series.size(), [&](std::size_t i) { return res.series[i].values[c]; });
  d["series"] = series;
  const dem::Simulation& sim = r.simulation();
  d["final"] = io::particles_as_bed(sim.particles(), r.config().box);
  return d;
}

void bind_scene_runs(py::module_& m) {
  py::class_<SceneRunHolder>(m, "SceneRun", "A DEM scene (poresift dem SCENE).")
      .def(py::init(&open_scene_run), py::arg("scene"), py::arg("steps") = py::none(), py::arg("time") = py::none(),
           py::arg("threads") = 0, py::arg("resume") = py::none())
      .def(
          "run",
          [](SceneRunHolder& h, std::optional<std::filesystem::path> out, py::object progress) {
            std::optional<io::SceneFiles> files;
            if (out) {
              std::filesystem::create_directories(*out);
              files.emplace(*out, *h.run, h.resumed);
            }
            const run::Outcome o = drive(
                [&](const run::ProgressCallback& p, const run::StopToken& s) {
                  return h.run->run(p, s, files ? &*files : nullptr);
                },
                progress);
            if (files) files->close();
            h.resumed = true;  // a second call appends to the files
            return outcome_name(o);
          },
          py::arg("out") = py::none(), py::arg("progress") = py::none())
      .def_property_readonly("finished", [](const SceneRunHolder& h) { return h.run->finished(); })
      .def_property_readonly("step", [](const SceneRunHolder& h) { return h.run->step(); })
      .def("write_checkpoint",
           [](const SceneRunHolder& h, const std::filesystem::path& dir) {
             py::gil_scoped_release no_gil;
             std::filesystem::create_directories(dir);
             io::write_scene_checkpoint(dir, *h.run);
           })
      .def(
          "write",
          [](const SceneRunHolder& h, const std::filesystem::path& dir, std::string_view out_label) {
            py::gil_scoped_release no_gil;
            io::write_scene_outputs(dir, *h.run, out_label);
          },
          py::arg("out"), py::arg("out_label") = "")
      .def(
          "summary_json",
          [](const SceneRunHolder& h, std::string_view out_label) {
            return io::scene_summary_json(*h.run, h.run->result(), out_label, -1);
          },
          py::arg("out_label") = "")
      .def("result", [](const SceneRunHolder& h) { return scene_result(*h.run); });
}

// ---- reproduce: reproduce::ReproduceRun ----

void bind_reproduce(py::module_& m) {
  py::class_<reproduce::ReproduceRun>(m, "ReproduceRun", "Every figure and number of the paper (poresift reproduce).")
      .def(py::init([](const std::filesystem::path& plan, const std::filesystem::path& out, bool quick, std::size_t jobs,
                       py::object draw_figures) {
             reproduce::ReproduceConfig c;
             c.plan = refusing("plan", [&] { return io::read_paper_plan(plan); });
             std::filesystem::create_directories(out);
             c.out = out;
             c.quick = quick;
             c.jobs = jobs;
             c.figures = !draw_figures.is_none();
             if (c.figures) {
               // Called on the run's thread: it takes the GIL for the Python callable.
               auto keep = std::make_shared<py::object>(draw_figures);
               c.draw_figures = [keep](const std::filesystem::path& thresholds, const std::filesystem::path& manifest) {
                 py::gil_scoped_acquire gil;
                 (*keep)(thresholds.string(), manifest.string());
               };
             }
             return refusing("plan", [&] { return std::make_unique<reproduce::ReproduceRun>(std::move(c)); });
           }),
           py::arg("plan"), py::arg("out"), py::arg("quick") = false, py::arg("jobs") = 0, py::arg("draw_figures") = py::none())
      .def(
          "run",
          [](reproduce::ReproduceRun& r, py::object progress) {
            return outcome_name(drive([&](const run::ProgressCallback& p, const run::StopToken& s) { return r.run(p, s); }, progress));
          },
          py::arg("progress") = py::none())
      .def("summary_json", [](const reproduce::ReproduceRun& r) { return reproduce::summary_json(r, -1); });
}

}  // namespace

void bind_runs(py::module_& m) {
  bind_percolation(m);
  bind_beds_runs(m);
  bind_scene_runs(m);
  bind_reproduce(m);
}

}  // namespace poresift::python
