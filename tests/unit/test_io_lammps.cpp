#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "poresift/io/bed_csv.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/lammps.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
namespace io = poresift::io;
using poresift::Vec3;
using poresift::bed::Bed;

namespace {

const fs::path data_dir = PORESIFT_TEST_DATA_DIR;
constexpr std::array<bool, 3> xy_periodic{true, true, false};

class Lammps : public poresift::test_support::ScratchDirTest {
 protected:

  template <typename Read>
  void expect_refused(const std::string& name, const std::string& text, std::size_t line, const std::string& needle,
                      Read read) const {
    const fs::path p = write(name, text);
    try {
      read(p);
      ADD_FAILURE() << "expected an InputError for:\n" << text;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.file, p);
      EXPECT_EQ(e.line, line) << e.what();
      const std::string prefix = line ? p.string() + ":" + std::to_string(line) + ": " : p.string() + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
      EXPECT_NE(e.message.find(needle), std::string::npos) << e.what();
    }
  }
  void expect_dump_refused(const std::string& text, std::size_t line, const std::string& needle) const {
    expect_refused("bad.dump", text, line, needle, [](const fs::path& p) { return io::read_lammps_dump(p); });
  }
  void expect_data_refused(const std::string& text, std::size_t line, const std::string& needle) const {
    expect_refused("bad.data", text, line, needle,
                   [](const fs::path& p) { return io::read_lammps_data(p, xy_periodic); });
  }

};

// A one-snapshot dump: ITEM lines on 1, 3, 5 and 9; box values on 6-8; atoms from line 10.
std::string dump(const std::string& columns, const std::vector<std::string>& rows, long natoms = -1,
                 const std::string& bounds = "pp pp ff", const std::string& zbox = "0 0.2") {
  std::string s = "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n" +
                  std::to_string(natoms < 0 ? static_cast<long>(rows.size()) : natoms) + "\nITEM: BOX BOUNDS " +
                  bounds + "\n0 0.05\n0 0.05\n" + zbox + "\nITEM: ATOMS " + columns + "\n";
  for (const auto& r : rows) s += r + "\n";
  return s;
}

// A data file: "N atoms" on line 3, box on 6-8, "Atoms # sphere" on 10, atoms from line 12.
std::string data(const std::vector<std::string>& atoms, long natoms = -1, const std::string& velocities = "",
                 const std::string& zbox = "0 0.2 zlo zhi", const std::string& style = " # sphere") {
  std::string s = "LAMMPS data file via write_data, test\n\n" +
                  std::to_string(natoms < 0 ? static_cast<long>(atoms.size()) : natoms) +
                  " atoms\n1 atom types\n\n0 0.05 xlo xhi\n0 0.05 ylo yhi\n" + zbox + "\n\nAtoms" + style + "\n\n";
  for (const auto& a : atoms) s += a + "\n";
  if (!velocities.empty()) s += "\nVelocities\n\n" + velocities;
  return s;
}

const std::vector<std::string> two_atoms = {"1 1 0.01 0.01 0.01 0.0025", "2 1 0.02 0.01 0.01 0.0025"};
const std::vector<std::string> two_data_atoms = {"1 1 0.005 2500 0.01 0.01 0.01 0 0 0",
                                                 "2 1 0.005 2500 0.02 0.01 0.01 0 0 0"};

std::unordered_map<std::int64_t, std::size_t> index_by_id(const Bed& bed) {
  std::unordered_map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < bed.size(); ++i) m[bed.id[i]] = i;
  return m;
}

bool close_relative(double a, double b, double tol) {
  return std::abs(a - b) <= tol * std::max(std::abs(a), std::abs(b));
}

}  // namespace

// ---- dump ----

TEST_F(Lammps, DumpReadsTheLastSnapshotByDefault) {
  const Bed bed = io::read_lammps_dump(data_dir / "small.dump");
  ASSERT_EQ(bed.size(), 4u);
  EXPECT_EQ(bed.box.periodic, xy_periodic);  // pp pp fm
  EXPECT_EQ(bed.box.hi, (Vec3{0.02, 0.02, 0.02}));
  EXPECT_EQ(bed.id, (std::vector<std::int64_t>{3, 1, 2, 4}));
  EXPECT_EQ(bed.type[0], 2);
  EXPECT_EQ(bed.position[0], (Vec3{0.0025, 0.0075, 0.0025}));
  EXPECT_EQ(bed.radius[3], 0.003);
  ASSERT_EQ(bed.velocity.size(), 4u);
  ASSERT_EQ(bed.angular_velocity.size(), 4u);
  EXPECT_EQ(bed.velocity[0], (Vec3{0, 0.125, 0}));
  EXPECT_EQ(bed.angular_velocity[0], (Vec3{1, 2, 3}));
}

TEST_F(Lammps, DumpReadsAChosenTimestepAndListsThemWhenAbsent) {
  EXPECT_EQ(io::lammps_dump_timesteps(data_dir / "small.dump"), (std::vector<std::int64_t>{0, 1000, 2000}));
  const Bed first = io::read_lammps_dump(data_dir / "small.dump", {.timestep = 0});
  EXPECT_EQ(first.position[0].z, 0.0125);
  const Bed mid = io::read_lammps_dump(data_dir / "small.dump", {.timestep = 1000});
  EXPECT_EQ(mid.position[3].z, 0.0115);
  EXPECT_EQ(mid.velocity[3].z, -0.5);
  try {
    io::read_lammps_dump(data_dir / "small.dump", {.timestep = 5});
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line, 0u);
    EXPECT_NE(e.message.find("no snapshot at timestep 5; its 3 snapshots are at timesteps 0, 1000, 2000"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Lammps, DumpMapsScaledAndUnwrappedCoordinatesAndDiameters) {
  const Bed scaled = io::parse_lammps_dump(dump("id type xs ys zs diameter", {"1 1 0.5 0.25 0.1 0.005"}), "memory");
  EXPECT_DOUBLE_EQ(scaled.position[0].x, 0.025);
  EXPECT_DOUBLE_EQ(scaled.position[0].y, 0.0125);
  EXPECT_DOUBLE_EQ(scaled.position[0].z, 0.02);
  EXPECT_EQ(scaled.radius[0], 0.0025);
  // Unwrapped positions on periodic axes are wrapped into the box; x is preferred over xu.
  const Bed unwrapped =
      io::parse_lammps_dump(dump("id type xu yu zu x radius", {"1 1 0.07 -0.01 0.1 0.03 0.001"}), "m");
  EXPECT_EQ(unwrapped.position[0].x, 0.03);
  EXPECT_NEAR(unwrapped.position[0].y, 0.04, 1e-17);
  EXPECT_EQ(unwrapped.position[0].z, 0.1);
}

TEST_F(Lammps, DumpRefusesAnEmptyFile) { expect_dump_refused("", 0, "is empty"); }

TEST_F(Lammps, DumpRefusesAFileThatIsNotADump) { expect_dump_refused("hello\n", 1, "expected 'ITEM: TIMESTEP'"); }

TEST_F(Lammps, DumpRefusesAWrongNumberOfAtoms) {
  expect_dump_refused(dump("id type x y z radius", two_atoms, 3), 4,
                      "NUMBER OF ATOMS says 3, but ITEM: ATOMS (line 9) is followed by 2 atom lines");
  expect_dump_refused(dump("id type x y z radius", two_atoms, 1), 4, "says 1");
}

TEST_F(Lammps, DumpReadsAFileWithoutAFinalNewlineAndDistrustsHugeCounts) {
  std::string text = dump("id type x y z radius", two_atoms);
  text.pop_back();
  EXPECT_EQ(io::parse_lammps_dump(text, "memory").size(), 2u);
  // A corrupt count must give the count error, not an attempt to reserve petabytes.
  expect_dump_refused(dump("id type x y z radius", two_atoms, 1000000000000000), 4, "says 1000000000000000");
  EXPECT_EQ(
      io::parse_lammps_data(data(two_data_atoms).substr(0, data(two_data_atoms).size() - 1), "m", xy_periodic).size(),
      2u);
  expect_data_refused(data(two_data_atoms, 1000000000000000), 10, "says 1000000000000000 atoms");
}

TEST_F(Lammps, DumpRefusesMissingColumns) {
  expect_dump_refused(dump("id type x y z", {"1 1 0.01 0.01 0.01"}), 9, "no radius or diameter column");
  expect_dump_refused(dump("type x y z radius", {"1 0.01 0.01 0.01 1"}), 9, "no id column");
  expect_dump_refused(dump("id type x y radius", {"1 1 0.01 0.01 1"}), 9, "no z coordinate");
  expect_dump_refused(dump("id type x y z radius vx vy", {"1 1 0.01 0.01 0.01 1 0 0"}), 9, "only some of vx vy vz");
  expect_dump_refused(dump("id type x y z radius x", {"1 1 0.01 0.01 0.01 1 0"}), 9, "names column x twice");
}

TEST_F(Lammps, DumpRefusesAWrongNumberOfFields) {
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 0.01 0.0025", "2 1 0.02 0.01 0.0025"}), 11,
                      "found 5 fields; expected 6");
}

TEST_F(Lammps, DumpRefusesNonNumericAndNonFiniteValues) {
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 zz 0.0025"}), 10, "z is 'zz'; expected a number");
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 0.01 0.0025", "2 1 nan 0.01 0.01 0.0025"}), 11,
                      "x is 'nan'; expected a finite number");
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 0.01 -inf"}), 10, "radius is '-inf'");
  expect_dump_refused(dump("id type x y z radius", {"one 1 0.01 0.01 0.01 0.0025"}), 10, "id is 'one'");
}

TEST_F(Lammps, DumpRefusesANonPositiveRadius) {
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 0.01 0"}), 10, "radius is 0; expected a radius > 0");
  expect_dump_refused(dump("id type x y z diameter", {"1 1 0.01 0.01 0.01 -1"}), 10, "diameter is -1");
}

TEST_F(Lammps, DumpRefusesACentreOutsideTheBoxOnABoundedAxis) {
  expect_dump_refused(dump("id type x y z radius", {"1 1 0.01 0.01 0.01 0.0025", "2 1 0.02 0.01 0.25 0.0025"}), 11,
                      "sphere 2 has z = 0.25, outside the box [0, 0.2] on the bounded axis z");
}

TEST_F(Lammps, DumpRefusesABadBox) {
  expect_dump_refused(dump("id type x y z radius", two_atoms, -1, "pp pp ff", "0.2 0.2"), 8,
                      "upper bound on z (0.2) is not above its lower bound (0.2)");
  expect_dump_refused(dump("id type x y z radius", two_atoms, -1, "xy xz yz pp pp ff"), 5, "triclinic");
  expect_dump_refused(dump("id type x y z radius", two_atoms, -1, "pp pf ff"), 5, "boundary flag 'pf' on y");
  expect_dump_refused(dump("id type x y z radius", two_atoms, -1, ""), 5, "0 boundary flags");
  expect_dump_refused(dump("id type x y z radius", two_atoms, -1, "pp pp ff", "0 0.2 0"), 8, "found 3 values");
}

TEST_F(Lammps, DumpRefusesDuplicateIds) {
  expect_dump_refused(dump("id type x y z radius", {"7 1 0.01 0.01 0.01 0.0025", "7 1 0.02 0.01 0.01 0.0025"}), 11,
                      "duplicate id 7, already used on line 10");
}

TEST_F(Lammps, DumpRefusesUnitsOtherThanSi) {
  expect_dump_refused("ITEM: UNITS\nlj\n" + dump("id type x y z radius", two_atoms), 2, "ITEM: UNITS is 'lj'");
}

// ---- data ----

TEST_F(Lammps, DataReadsAtomsVelocitiesAndTakesPeriodicityFromTheCaller) {
  const Bed bed = io::read_lammps_data(data_dir / "small.data", {false, true, true});
  ASSERT_EQ(bed.size(), 4u);
  EXPECT_EQ(bed.box.periodic, (std::array<bool, 3>{false, true, true}));
  EXPECT_EQ(bed.box.hi, (Vec3{0.02, 0.02, 0.02}));
  EXPECT_EQ(bed.id, (std::vector<std::int64_t>{1, 2, 3, 4}));
  EXPECT_EQ(bed.radius[2], 0.002);  // diameter / 2
  EXPECT_EQ(bed.position[3], (Vec3{0.005, 0.005, 0.0065}));
  // Velocities listed in another order than Atoms land on the right atoms.
  EXPECT_EQ(bed.velocity[2], (Vec3{0, 0.125, 0}));
  EXPECT_EQ(bed.angular_velocity[2], (Vec3{1, 2, 3}));
  EXPECT_EQ(bed.velocity[0], (Vec3{0, 0, -0.5}));
}

TEST_F(Lammps, DataWithoutImageFlagsOrVelocities) {
  const Bed bed = io::parse_lammps_data(data({"1 1 0.005 2500 0.06 0.01 0.01"}, -1, "", "0 0.2 zlo zhi", ""), "memory",
                                        xy_periodic);
  EXPECT_NEAR(bed.position[0].x, 0.01, 1e-17);
  EXPECT_TRUE(bed.velocity.empty());
}

TEST_F(Lammps, DataRefusesAnEmptyFile) { expect_data_refused(" \n", 0, "is empty"); }

TEST_F(Lammps, DataRefusesAMissingHeaderOrSection) {
  expect_data_refused("title\n\n0 0.05 xlo xhi\n0 0.05 ylo yhi\n0 0.2 zlo zhi\n\nAtoms\n\n", 7, "no 'N atoms' line");
  expect_data_refused("title\n\n1 atoms\n0 0.05 xlo xhi\n0 0.2 zlo zhi\n\nAtoms\n\n", 7, "no 'ylo yhi' line");
  expect_data_refused("title\n\n1 atoms\n0 0.05 xlo xhi\n0 0.05 ylo yhi\n0 0.2 zlo zhi\n\nMasses\n\n1 1\n", 0,
                      "has no Atoms section");
}

TEST_F(Lammps, DataRefusesAWrongNumberOfAtoms) {
  expect_data_refused(data(two_data_atoms, 3), 10, "the Atoms section has 2 lines, but the header (line 3) says 3");
}

TEST_F(Lammps, DataRefusesAWrongNumberOfFields) {
  expect_data_refused(data({"1 1 0.005 2500 0.01 0.01 0.01 0 0 0", "2 1 0.005 0.02 0.01 0.01"}), 13,
                      "found 6 fields; expected 7");
  expect_data_refused(data(two_data_atoms, -1, "1 0 0 0 0 0 0\n2 0 0 0 0 0\n"), 18, "found 6 fields; expected 7");
}

TEST_F(Lammps, DataRefusesNonNumericAndNonFiniteValues) {
  expect_data_refused(data({"1 1 0.005 2500 0.01 0.01 0.01", "2 1 0.005 2500 0.02 y 0.01"}), 13, "y is 'y'");
  expect_data_refused(data({"1 1 0.005 2500 0.01 0.01 NaN"}), 12, "z is 'NaN'; expected a finite number");
  expect_data_refused(data({"1 1 0.005 2500 0.01 0.01 0.01 0 0 0.5"}), 12, "iz is '0.5'; expected an integer");
  expect_data_refused(data(two_data_atoms, -1, "1 0 0 0 0 0 0\n2 0 inf 0 0 0 0\n"), 18, "vy is 'inf'");
}

TEST_F(Lammps, DataRefusesANonPositiveDiameter) {
  expect_data_refused(data({"1 1 0 2500 0.01 0.01 0.01"}), 12, "diameter is 0; expected a diameter > 0");
}

TEST_F(Lammps, DataRefusesACentreOutsideTheBoxOnABoundedAxis) {
  expect_data_refused(data({"1 1 0.005 2500 0.01 0.01 0.01", "2 1 0.005 2500 0.01 0.01 -0.001"}), 13,
                      "sphere 2 has z = -0.001, outside the box [0, 0.2]");
}

TEST_F(Lammps, DataRefusesABadBox) {
  expect_data_refused(data(two_data_atoms, -1, "", "0.3 0.2 zlo zhi"), 8, "upper bound on z (0.2)");
  expect_data_refused("title\n\n1 atoms\n0 0.05 xlo xhi\n0 0.05 ylo yhi\n0 0.2 zlo zhi\n0.01 0 0 xy xz yz\n\nAtoms\n\n",
                      7, "triclinic");
}

TEST_F(Lammps, DataRefusesDuplicateIds) {
  expect_data_refused(data({"4 1 0.005 2500 0.01 0.01 0.01", "4 1 0.005 2500 0.02 0.01 0.01"}), 13,
                      "duplicate id 4, already used on line 12");
}

TEST_F(Lammps, DataRefusesBadVelocities) {
  expect_data_refused(data(two_data_atoms, -1, "1 0 0 0 0 0 0\n3 0 0 0 0 0 0\n"), 18,
                      "id 3, which is not in the Atoms");
  expect_data_refused(data(two_data_atoms, -1, "1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n"), 18, "id 1 twice (first on line 17)");
  expect_data_refused(data(two_data_atoms, -1, "1 0 0 0 0 0 0\n"), 15, "the Velocities section has 1 lines");
}

TEST_F(Lammps, DataRefusesAnotherAtomStyle) {
  expect_data_refused(data({"1 1 0 0.01 0.01 0.01"}, -1, "", "0 0.2 zlo zhi", " # atomic"), 10,
                      "atom_style 'atomic'; expected sphere");
}

// ---- read_bed: one entry point for all formats ----

TEST_F(Lammps, ReadBedDetectsEveryFormatAndTheyAgree) {
  const Bed from_dump = io::read_bed(data_dir / "small.dump");
  const Bed from_data = io::read_bed(data_dir / "small.data");
  const fs::path csv = dir_ / "small.csv";
  io::write_bed_csv(csv, from_data);
  const Bed from_csv = io::read_bed(csv);
  EXPECT_EQ(from_data.box.periodic, xy_periodic);  // ReadOptions' default for data files
  const auto dump_index = index_by_id(from_dump);
  ASSERT_EQ(from_dump.size(), from_data.size());
  for (std::size_t i = 0; i < from_data.size(); ++i) {
    const std::size_t j = dump_index.at(from_data.id[i]);
    EXPECT_EQ(from_dump.position[j], from_data.position[i]);
    EXPECT_EQ(from_dump.radius[j], from_data.radius[i]);
    EXPECT_EQ(from_dump.velocity[j], from_data.velocity[i]);
    EXPECT_EQ(from_dump.angular_velocity[j], from_data.angular_velocity[i]);
    EXPECT_EQ(from_csv.position[i], from_data.position[i]);
  }
  EXPECT_EQ(io::read_bed(data_dir / "small.dump", io::BedFormat::automatic, {.dump_timestep = 1000}).position[0].z,
            0.0075);
  io::ReadOptions all_periodic;
  all_periodic.data_periodic = {true, true, true};
  EXPECT_EQ(io::read_bed(data_dir / "small.data", io::BedFormat::lammps_data, all_periodic).box.periodic,
            (std::array<bool, 3>{true, true, true}));
}

TEST_F(Lammps, ReadBedListsTheFormatsWhenItCannotTell) {
  expect_refused("mystery.txt", "1 2 3\n4 5 6\n", 0, "expected a poresift bed",
                 [](const fs::path& p) { return io::read_bed(p); });
  expect_refused("empty.txt", "", 0, "is empty", [](const fs::path& p) { return io::read_bed(p); });
  // A named format is used even when the content says otherwise.
  expect_refused("named.csv", dump("id type x y z radius", two_atoms), 1, "'# poresift bed v1'",
                 [](const fs::path& p) { return io::read_bed(p, io::BedFormat::poresift_csv); });
}

TEST(BedFormat, ParsesTheCliNames) {
  EXPECT_EQ(io::parse_bed_format("auto"), io::BedFormat::automatic);
  EXPECT_EQ(io::parse_bed_format("csv"), io::BedFormat::poresift_csv);
  EXPECT_EQ(io::parse_bed_format("dump"), io::BedFormat::lammps_dump);
  EXPECT_EQ(io::parse_bed_format("data"), io::BedFormat::lammps_data);
  EXPECT_EQ(io::parse_bed_format("CSV"), std::nullopt);
  EXPECT_EQ(io::parse_bed_format(""), std::nullopt);
  for (auto f : {io::BedFormat::automatic, io::BedFormat::poresift_csv, io::BedFormat::lammps_dump,
                 io::BedFormat::lammps_data}) {
    EXPECT_EQ(io::parse_bed_format(io::bed_format_name(f)), f);
  }
}

// ---- the LIGGGHTS bed in tests/data/liggghts (a real write_data and write_dump of the same bed) ----

TEST(LammpsLiggghts, LiggghtsDumpAndDataAgreeOnEverySphere) {
  const fs::path dir = fs::path(PORESIFT_TEST_DATA_DIR) / "liggghts";
  const Bed dump_bed = io::read_lammps_dump(dir / "bed.dump");
  const Bed data_bed = io::read_lammps_data(dir / "bed.data", xy_periodic);
  for (const Bed* bed : {&dump_bed, &data_bed}) {
    ASSERT_EQ(bed->size(), 1800u);
    EXPECT_EQ(bed->min_radius(), 0.0025);
    EXPECT_EQ(bed->max_radius(), 0.0025);
    EXPECT_EQ(bed->box.lo, (Vec3{0, 0, 0}));
    EXPECT_EQ(bed->box.hi, (Vec3{0.05, 0.05, 0.2}));
    EXPECT_EQ(bed->box.periodic, xy_periodic);
  }
  EXPECT_EQ(data_bed.velocity.size(), 1800u);
  EXPECT_TRUE(dump_bed.velocity.empty());
  const auto dump_index = index_by_id(dump_bed);
  ASSERT_EQ(dump_index.size(), 1800u);
  for (std::size_t i = 0; i < data_bed.size(); ++i) {
    const auto it = dump_index.find(data_bed.id[i]);
    ASSERT_NE(it, dump_index.end()) << data_bed.id[i];
    const Vec3& a = data_bed.position[i];
    const Vec3& b = dump_bed.position[it->second];
    EXPECT_TRUE(close_relative(a.x, b.x, 1e-15) && close_relative(a.y, b.y, 1e-15) && close_relative(a.z, b.z, 1e-15))
        << "id " << data_bed.id[i];
    EXPECT_EQ(data_bed.type[i], dump_bed.type[it->second]);
  }
}
