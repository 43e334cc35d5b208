// poresift.Bed: the library's bed::Bed (spheres in a box with per-axis periodicity), from numpy
// arrays or from any file the CLI reads; its arrays are read-only numpy views of the Bed's own
// storage (no copy on the way out).
#include <cmath>
#include <filesystem>
#include <numeric>

#include <fmt/format.h>

#include "common.hpp"
#include "poresift/bed/bed.hpp"
#include "poresift/io/bed_csv.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/vtk.hpp"

namespace poresift::python {
namespace {

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::array<bool, 3> periodic_of(const std::string& text, std::string_view what) {
  const auto p = bed::parse_periodic_axes(text);
  if (!p) raise_input_error(fmt::format("{}: '{}' is not a set of axes; expected letters x, y, z (e.g. 'xy') or 'none'", what, text));
  return *p;
}

// A bed from arrays, with the checks every bed reader ends with (io::detail::finish_bed): a centre
// outside the box on a bounded axis and duplicate ids are refused, centres on periodic axes are
// wrapped. Its messages name the row of `centers`.
bed::Bed make_bed(const CArray& centers, const CArray& radii, const CArray& box, const std::string& periodic,
                  std::optional<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>> ids,
                  std::optional<py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>> types,
                  double reference_diameter, std::optional<CArray> velocities) {
  bed::Bed b;
  b.position = vec3s(centers, "centers");
  b.radius = doubles(radii, "radii");
  const std::size_t n = b.position.size();
  if (b.radius.size() != n) raise_input_error(fmt::format("radii: {} values for {} centers", b.radius.size(), n));
  if (box.ndim() != 2 || box.shape(0) != 2 || box.shape(1) != 3)
    raise_input_error("box: expected [[x_lo, y_lo, z_lo], [x_hi, y_hi, z_hi]] (a 2 x 3 array, metres)");
  b.box.lo = {box.at(0, 0), box.at(0, 1), box.at(0, 2)};
  b.box.hi = {box.at(1, 0), box.at(1, 1), box.at(1, 2)};
  b.box.periodic = periodic_of(periodic, "periodic");
  for (int a = 0; a < 3; ++a)
    if (!(bed::coordinate(b.box.hi, a) > bed::coordinate(b.box.lo, a)) || !std::isfinite(bed::coordinate(b.box.hi, a)) ||
        !std::isfinite(bed::coordinate(b.box.lo, a)))
      raise_input_error(fmt::format("box: axis {} has lo = {}, hi = {}; expected finite bounds with hi > lo", "xyz"[a],
                                    bed::coordinate(b.box.lo, a), bed::coordinate(b.box.hi, a)));
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& c = b.position[i];
    if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z))
      raise_input_error(fmt::format("centers: row {} is not finite", i));
    if (!(b.radius[i] > 0.0) || !std::isfinite(b.radius[i]))
      raise_input_error(fmt::format("radii: row {} is {}; expected a finite radius > 0 m", i, b.radius[i]));
  }
  if (ids) {
    if (ids->ndim() != 1 || static_cast<std::size_t>(ids->shape(0)) != n) raise_input_error("ids: expected one id per sphere");
    b.id.assign(ids->data(), ids->data() + n);
  } else {
    b.id.resize(n);
    std::iota(b.id.begin(), b.id.end(), std::int64_t{1});
  }
  if (types) {
    if (types->ndim() != 1 || static_cast<std::size_t>(types->shape(0)) != n) raise_input_error("types: expected one type per sphere");
    b.type.assign(types->data(), types->data() + n);
  } else {
    b.type.assign(n, 1);
  }
  if (velocities) {
    b.velocity = vec3s(*velocities, "velocities");
    if (b.velocity.size() != n) raise_input_error("velocities: expected one row per sphere");
  }
  if (!(reference_diameter >= 0.0) || !std::isfinite(reference_diameter))
    raise_input_error("reference_diameter: expected a finite D >= 0 m (0: the midpoint of the diameter range)");
  b.reference_diameter_m = reference_diameter;
  std::vector<std::size_t> rows(n);
  std::iota(rows.begin(), rows.end(), std::size_t{0});
  try {
    io::detail::finish_bed(b, rows, "centers");
  } catch (const io::InputError& e) {
    raise_input_error(fmt::format("Bed: row {} of centers: {}", e.line, e.message));
  }
  return b;
}

py::array_t<double> box_array(const bed::Box& box) {
  std::vector<Vec3> corners{box.lo, box.hi};
  return to_numpy(std::move(corners));
}

}  // namespace

void bind_beds(py::module_& m) {
  py::class_<bed::Bed>(m, "Bed", "Spheres in a box whose axes are each periodic or bounded (metres).")
      .def(py::init(&make_bed), py::arg("centers"), py::arg("radii"), py::arg("box"), py::arg("periodic") = "xy",
           py::arg("ids") = py::none(), py::arg("types") = py::none(), py::arg("reference_diameter") = 0.0,
           py::arg("velocities") = py::none(),
           "centers (N, 3) [m], radii (N,) [m], box [[x_lo, y_lo, z_lo], [x_hi, y_hi, z_hi]] [m], periodic axes "
           "('xy': the paper's bed; 'xyz'; 'none'), ids (default 1..N), types (default 1), reference_diameter D "
           "[m] (0: the midpoint of the diameter range), velocities (N, 3) [m/s]. Centres on periodic axes are "
           "wrapped into the box; one outside it on a bounded axis is refused.")
      .def("__len__", &bed::Bed::size)
      .def_property_readonly("centers", [](py::object self) { return view(self.cast<const bed::Bed&>().position, self); })
      .def_property_readonly("radii", [](py::object self) { return view(self.cast<const bed::Bed&>().radius, self); })
      .def_property_readonly("ids", [](py::object self) { return view(self.cast<const bed::Bed&>().id, self); })
      .def_property_readonly("types", [](py::object self) { return view(self.cast<const bed::Bed&>().type, self); })
      .def_property_readonly("velocities",
                             [](py::object self) -> py::object {
                               const auto& b = self.cast<const bed::Bed&>();
                               if (b.velocity.empty()) return py::none();
                               return view(b.velocity, self);
                             })
      .def_property_readonly("box", [](const bed::Bed& b) { return box_array(b.box); })
      .def_property_readonly("periodic", [](const bed::Bed& b) { return std::string(bed::periodic_axes_name(b.box.periodic)); })
      .def_property_readonly("reference_diameter", &bed::Bed::reference_diameter)
      .def("__repr__", [](const bed::Bed& b) {
        return fmt::format("poresift.Bed({} spheres, box [{}, {}, {}] x [{}, {}, {}] m, periodic '{}', D = {:.6g} m)", b.size(),
                           b.box.lo.x, b.box.lo.y, b.box.lo.z, b.box.hi.x, b.box.hi.y, b.box.hi.z,
                           bed::periodic_axes_name(b.box.periodic), b.reference_diameter());
      });

  m.def(
      "read_bed",
      [](const std::filesystem::path& path, const std::string& format, const std::string& periodic,
         std::optional<std::int64_t> timestep) {
        const auto f = io::parse_bed_format(format);
        if (!f) raise_input_error(fmt::format("format: '{}' is not a format; allowed: auto, csv, dump, data", format));
        io::ReadOptions read;
        read.data_periodic = periodic_of(periodic, "periodic");
        read.dump_timestep = timestep;
        if (!std::filesystem::exists(path)) raise_input_error(fmt::format("read_bed: no such file '{}'", path.string()));
        py::gil_scoped_release no_gil;
        return io::read_bed(path, *f, read);
      },
      "A bed from a file the CLI reads: format 'auto' (detected), 'csv' (poresift's), 'dump' (LAMMPS/LIGGGHTS dump "
      "custom; `timestep`: which snapshot, default the last) or 'data' (LAMMPS data, atom_style sphere; it does not "
      "record periodicity: `periodic`).",
      py::arg("path"), py::arg("format") = "auto", py::arg("periodic") = "xy", py::arg("timestep") = py::none());
  m.def(
      "write_bed",
      [](const bed::Bed& b, const std::filesystem::path& path) {
        py::gil_scoped_release no_gil;
        io::write_bed_csv(path, b);
      },
      "Writes the bed as poresift's CSV (every double with %.17g: it reads back bit for bit); whole or not at all.",
      py::arg("bed"), py::arg("path"));
  m.def(
      "to_vtk",
      [](const bed::Bed& b, const std::filesystem::path& path) {
        py::gil_scoped_release no_gil;
        io::write_spheres_vtp(path, b);
      },
      "Writes the bed as a VTK PolyData file (.vtp) for ParaView: points at the centres with radius, diameter, type, id.",
      py::arg("bed"), py::arg("path"));
}

}  // namespace poresift::python
