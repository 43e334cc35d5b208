#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "poresift/io/csv.hpp"
#include "poresift/io/input_error.hpp"

namespace fs = std::filesystem;

TEST(Csv, RoundTripsDoublesBitForBitAndLeavesNonFiniteCellsEmpty) {
  const fs::path dir = fs::temp_directory_path() / "poresift_test_csv";
  fs::create_directories(dir);
  const fs::path path = dir / "t.csv";
  const double third = 1.0 / 3.0;
  poresift::study::Table t{{"a", "b"}, {{third, std::nan("")}, {1e-300, INFINITY}}};
  poresift::io::write_csv(path, t, {"hello"});
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# hello");
  std::getline(in, line);
  EXPECT_EQ(line, "a,b");
  std::getline(in, line);
  EXPECT_EQ(std::stod(line.substr(0, line.find(','))), third);
  EXPECT_EQ(line.back(), ',');
  std::getline(in, line);
  EXPECT_EQ(std::stod(line.substr(0, line.find(','))), 1e-300);
  EXPECT_FALSE(fs::exists(dir / "t.csv.partial"));
  fs::remove_all(dir);
}

TEST(Csv, FailureNamesTheFileAndLeavesNothingBehind) {
  const fs::path path = fs::temp_directory_path() / "poresift_no_such_dir" / "x.csv";
  try {
    poresift::io::write_csv(path, {{"a"}, {{1.0}}});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.csv"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(Csv, ReadCsvGivesBackWhatWriteCsvWroteAndNamesABadLine) {
  const fs::path dir = fs::temp_directory_path() / "poresift_test_csv_read";
  fs::create_directories(dir);
  const double third = 1.0 / 3.0;
  const poresift::study::Table t{{"x", "y"}, {{third, std::nan("")}, {-2.5e-17, 7.0}}};
  poresift::io::write_csv(dir / "t.csv", t, {"a comment"});
  const poresift::study::Table back = poresift::io::read_csv(dir / "t.csv");
  EXPECT_EQ(back.columns, t.columns);
  ASSERT_EQ(back.rows.size(), 2u);
  EXPECT_EQ(back.rows[0][0], third);
  EXPECT_TRUE(std::isnan(back.rows[0][1]));  // the empty cell of a non-finite value
  EXPECT_EQ(back.rows[1][0], -2.5e-17);
  std::ofstream(dir / "bad.csv") << "# c\nx,y\n1,2\n3,oops\n";
  try {
    (void)poresift::io::read_csv(dir / "bad.csv");
    FAIL() << "a cell that is not a number was read";
  } catch (const poresift::io::InputError& e) {
    EXPECT_EQ(e.line, 4u) << e.what();
  }
  std::ofstream(dir / "short.csv") << "x,y\n1\n";
  EXPECT_THROW((void)poresift::io::read_csv(dir / "short.csv"), poresift::io::InputError);
  fs::remove_all(dir);
}

TEST(Csv, LabelledTableWritesEachColumnInItsOwnFormat) {
  const fs::path dir = fs::temp_directory_path() / "poresift_test_csv_labelled";
  fs::create_directories(dir);
  poresift::io::write_labelled_csv(dir / "l.csv", {"pdfs", {"case", "x", "n"}, {"a", "b"}, {{0.123456789012, 3.0}, {2.0, 41.6}},
                                                   {".4g", ".0f"}});
  poresift::io::write_labelled_csv(dir / "u.csv", {"curves", {"R", "p"}, {}, {{6.5, 0.25}}, {".6g", ".9g"}});
  const auto text = [](const fs::path& p) {
    std::stringstream s;
    s << std::ifstream(p).rdbuf();
    return s.str();
  };
  EXPECT_EQ(text(dir / "l.csv"), "# pdfs\ncase,x,n\na,0.1235,3\nb,2,42\n");
  EXPECT_EQ(text(dir / "u.csv"), "# curves\nR,p\n6.5,0.25\n");
  fs::remove_all(dir);
}
