// io::write_dem_state / read_dem_state: a DEM checkpoint's dynamic state reads back bit for bit,
// and a malformed file is refused with its line.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <string>

#include "poresift/io/dem_state.hpp"
#include "poresift/io/input_error.hpp"
#include "scratch_dir.hpp"

using namespace poresift;

using IoDemState = test_support::ScratchDirTest;

TEST_F(IoDemState, RoundTripIsBitExact) {
  dem::DynamicState s;
  s.step = 123456789;
  s.force_n = {{0.1, -2.5e-300, 1.0 / 3.0}, {std::numeric_limits<double>::denorm_min(), 0.0, -0.0}};
  s.torque_n_m = {{1e-20, 2e-20, -3e-20}, {0, 0, 7.0}};
  s.pair_histories = {{0, 1, {1e-9, -2e-9, std::nextafter(1.0, 2.0)}}};
  s.wall_histories = {{1, 0, {-4e-10, 0, 0}}};
  s.wall_position_m = {0.0125};
  s.wall_velocity_m_s = {-1e-3 / 7.0};
  const auto path = dir_ / "state.csv";
  io::write_dem_state(path, s);
  const dem::DynamicState r = io::read_dem_state(path);
  EXPECT_EQ(r.step, s.step);
  EXPECT_EQ(r.force_n, s.force_n);
  EXPECT_EQ(r.torque_n_m, s.torque_n_m);
  ASSERT_EQ(r.pair_histories.size(), 1u);
  EXPECT_EQ(r.pair_histories[0].i, 0u);
  EXPECT_EQ(r.pair_histories[0].j, 1u);
  EXPECT_EQ(r.pair_histories[0].history_m, s.pair_histories[0].history_m);
  ASSERT_EQ(r.wall_histories.size(), 1u);
  EXPECT_EQ(r.wall_histories[0].history_m, s.wall_histories[0].history_m);
  EXPECT_EQ(r.wall_position_m, s.wall_position_m);
  EXPECT_EQ(r.wall_velocity_m_s, s.wall_velocity_m_s);
}

TEST_F(IoDemState, MalformedFilesNameTheLine) {
  const auto path = dir_ / "state.csv";
  const auto expect_line = [&](const std::string& text, std::size_t line, const std::string& fragment) {
    std::ofstream(path) << text;
    try {
      io::read_dem_state(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.line, line) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::string head = "# poresift dem state v1\n";
  expect_line("step,1\n", 1, "poresift dem state v1");
  expect_line(head + "step,1\nforce,0,1,2,3\n", 3, "expected force,P");
  expect_line(head + "step,1\nforce,1,0,0,0,0,0,0\n", 3, "particle order");
  expect_line(head + "step,1\npair,3,2,0,0,0\n", 3, "I < J");
  expect_line(head + "step,1\npair,1,2,nan,0,0\n", 3, "spring");
  expect_line(head + "step,1\nspring,1,2,0,0,0\n", 3, "unknown record");
  expect_line(head, 0, "step");
  expect_line("", 0, "empty");
}

TEST_F(IoDemState, InternalOrderRoundTripsAndVersionOneReadsAsGivenOrder) {
  dem::DynamicState s;
  s.step = 7;
  s.force_n = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  s.torque_n_m = {{0, 0, 1}, {0, 0, 2}, {0, 0, 3}};
  s.order = {2, 0, 1};
  const auto path = dir_ / "state.csv";
  io::write_dem_state(path, s);
  EXPECT_EQ(io::read_dem_state(path).order, s.order);
  // A v1 file (no order: the engine kept the given order) reads with an empty order; v1 knows no
  // order records, and v2's must come in slot order.
  std::ofstream(path) << "# poresift dem state v1\nstep,3\nforce,0,1,2,3,0,0,0\n";
  EXPECT_TRUE(io::read_dem_state(path).order.empty());
  std::ofstream(path) << "# poresift dem state v1\nstep,3\norder,0,0\n";
  EXPECT_THROW(io::read_dem_state(path), io::InputError);
  std::ofstream(path) << "# poresift dem state v2\nstep,3\norder,1,0\n";
  EXPECT_THROW(io::read_dem_state(path), io::InputError);
}
