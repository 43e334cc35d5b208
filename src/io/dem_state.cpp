#include "poresift/io/dem_state.hpp"

#include <fmt/format.h>

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "poresift/io/csv.hpp"
#include "poresift/io/input_error.hpp"

namespace poresift::io {

namespace {

constexpr std::string_view kHeader = "# poresift dem state v2";
// v1 files (before the engine's internal order) have no order records: the identity, which is
// what the engine that wrote them used.
constexpr std::string_view kHeaderV1 = "# poresift dem state v1";

std::string g17(double x) { return fmt::format("{:.17g}", x); }
std::string vec(const Vec3& v) { return g17(v.x) + "," + g17(v.y) + "," + g17(v.z); }

}  // namespace

void write_dem_state(const std::filesystem::path& path, const dem::DynamicState& s) {
  std::string out;
  out.reserve(96 * (s.force_n.size() + s.pair_histories.size() + s.wall_histories.size()) + 256);
  out += kHeader;
  out += "\n# step,N | force,P,FX,FY,FZ,TX,TY,TZ | pair,I,J,HX,HY,HZ | wall_spring,P,W,HX,HY,HZ | wall,W,POSITION,VELOCITY"
         " | order,A,P\n";
  out += fmt::format("step,{}\n", s.step);
  for (std::size_t p = 0; p < s.force_n.size(); ++p)
    out += fmt::format("force,{},{},{}\n", p, vec(s.force_n[p]), vec(s.torque_n_m[p]));
  for (const auto& h : s.pair_histories) out += fmt::format("pair,{},{},{}\n", h.i, h.j, vec(h.history_m));
  for (const auto& h : s.wall_histories) out += fmt::format("wall_spring,{},{},{}\n", h.particle, h.wall, vec(h.history_m));
  for (std::size_t w = 0; w < s.wall_position_m.size(); ++w)
    out += fmt::format("wall,{},{},{}\n", w, g17(s.wall_position_m[w]), g17(s.wall_velocity_m_s[w]));
  for (std::size_t a = 0; a < s.order.size(); ++a) out += fmt::format("order,{},{}\n", a, s.order[a]);
  write_file_atomically(path, out);
}

dem::DynamicState read_dem_state(const std::filesystem::path& path) {
  const detail::FileText file(path);
  detail::LineCursor cursor(file.text());
  std::string_view line;
  std::vector<std::string_view> f;
  dem::DynamicState s;
  bool header = false, have_step = false, v1 = false;
  const auto fail = [&](const std::string& what) -> void { throw InputError(path, cursor.line_number(), what); };
  const auto index = [&](std::string_view token, std::string_view what) {
    const std::int64_t v = detail::parse_int64(token, what, path, cursor.line_number());
    if (v < 0 || v > std::numeric_limits<std::uint32_t>::max())
      fail(fmt::format("{} {} is out of range (0 ... 4294967295)", what, v));
    return static_cast<std::uint32_t>(v);
  };
  const auto number = [&](std::size_t at, std::string_view what) {
    return detail::parse_finite(f[at], what, path, cursor.line_number());
  };
  const auto vec3 = [&](std::size_t at, std::string_view what) {
    return Vec3{number(at, what), number(at + 1, what), number(at + 2, what)};
  };
  const auto fields = [&](std::size_t want, std::string_view form) {
    if (f.size() != want) fail(fmt::format("'{}' has {} fields; expected {}", f[0], f.size(), form));
  };
  while (cursor.next(line)) {
    const std::string_view t = detail::trim(line);
    if (!header) {
      if (t != kHeader && t != kHeaderV1)
        fail(fmt::format("expected the first line '{}' or '{}' (not a poresift dem state file)", kHeader, kHeaderV1));
      header = true;
      v1 = t == kHeaderV1;
      continue;
    }
    if (t.empty() || t.front() == '#') continue;
    detail::split_commas(t, f);
    if (f[0] == "step") {
      fields(2, "step,N");
      s.step = static_cast<std::size_t>(detail::parse_int64(f[1], "step", path, cursor.line_number()));
      have_step = true;
    } else if (f[0] == "force") {
      fields(8, "force,P,FX,FY,FZ,TX,TY,TZ");
      if (index(f[1], "particle") != s.force_n.size())
        fail(fmt::format("force records must come in particle order; expected particle {}", s.force_n.size()));
      s.force_n.push_back(vec3(2, "force"));
      s.torque_n_m.push_back(vec3(5, "torque"));
    } else if (f[0] == "pair") {
      fields(6, "pair,I,J,HX,HY,HZ");
      const std::uint32_t i = index(f[1], "particle I"), j = index(f[2], "particle J");
      if (!(i < j)) fail(fmt::format("pair {},{}: expected I < J", i, j));
      s.pair_histories.push_back({i, j, vec3(3, "spring")});
    } else if (f[0] == "wall_spring") {
      fields(6, "wall_spring,P,W,HX,HY,HZ");
      s.wall_histories.push_back({index(f[1], "particle"), index(f[2], "wall"), vec3(3, "spring")});
    } else if (f[0] == "wall") {
      fields(4, "wall,W,POSITION,VELOCITY");
      if (index(f[1], "wall") != s.wall_position_m.size())
        fail(fmt::format("wall records must come in wall order; expected wall {}", s.wall_position_m.size()));
      s.wall_position_m.push_back(number(2, "wall position"));
      s.wall_velocity_m_s.push_back(number(3, "wall velocity"));
    } else if (f[0] == "order" && !v1) {
      fields(3, "order,A,P");
      if (index(f[1], "slot") != s.order.size())
        fail(fmt::format("order records must come in slot order; expected slot {}", s.order.size()));
      s.order.push_back(index(f[2], "particle"));
    } else {
      fail(fmt::format("unknown record {}; allowed: step, force, pair, wall_spring, wall{}", detail::quoted(f[0]),
                       v1 ? " (order only from v2 on)" : ", order"));
    }
  }
  if (!header) throw InputError(path, 0, "the file is empty; expected a poresift dem state");
  if (!have_step) throw InputError(path, 0, "no 'step,N' record");
  return s;
}

}  // namespace poresift::io
