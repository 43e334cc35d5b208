#include "poresift/packing/ls_growth.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

namespace poresift::packing {

// ---- kernels ----

namespace {

// The kernels' bodies, inline so that the event loop below gets them inlined; the public
// functions are the same code.
inline double collision_time_of(const GrowingPair& pair) noexcept {
  // |r + v t|^2 = (sigma + sigma' t)^2  <=>  a t^2 + 2 b t + c = 0 with
  // a = v.v - sigma'^2, b = r.v - sigma sigma', c = r.r - sigma^2 (c > 0 while apart).
  const double rate = pair.contact_growth_rate;
  const double sigma = pair.contact_distance;
  const double a = norm2(pair.relative_velocity) - rate * rate;
  const double b = dot(pair.separation, pair.relative_velocity) - sigma * rate;
  const double c = norm2(pair.separation) - sigma * sigma;
  if (b < 0.0) {
    // The gap closes now. Of the two roots, the smaller positive one is c / (-b + sqrt(b^2 - ac)),
    // the form without cancellation; it also covers a <= 0 (growth outruns the relative speed).
    if (c <= 0.0) return 0.0;
    const double discriminant = b * b - a * c;
    if (discriminant < 0.0) return kNoCollision;  // a > 0: the spheres pass each other
    return c / (-b + std::sqrt(discriminant));
  }
  // The gap opens now; it closes again only if the growth outruns the relative speed (a < 0), at
  // the larger root, (-b - sqrt(b^2 - ac)) / a, with both terms of the numerator negative.
  // Touching (c <= 0) with b >= 0 implies |v| >= r.v / |r| >= sigma sigma' / |r| >= sigma', so
  // a >= 0: such a pair parts for good, and a rounded a < 0 must not bring it back at t = 0.
  if (a >= 0.0 || c <= 0.0) return kNoCollision;
  const double discriminant = b * b - a * c;
  return (-b - std::sqrt(discriminant)) / a;
}

inline double wall_time_of(const GrowingSphereWall& contact) noexcept {
  const double closing_speed = contact.speed_towards_wall + contact.radius_growth_rate;
  if (closing_speed <= 0.0) return kNoCollision;
  const double gap = contact.centre_to_wall - contact.radius;
  if (gap <= 0.0) return 0.0;
  return gap / closing_speed;
}

inline double exit_time_of(const GrowingSphereInNeighbourhood& sphere) noexcept {
  // |d + v t|^2 = (room - r' t)^2  <=>  a t^2 + 2 b t + c = 0 with a = v.v - r'^2,
  // b = d.v + room r', c = d.d - room^2 < 0 inside. The one root that leaves the neighbourhood
  // is (-b + sqrt(b^2 - ac)) / a = -c / (b + sqrt(b^2 - ac)), the form that also holds for a <= 0.
  const double rate = sphere.radius_growth_rate;
  const double room = sphere.room;
  const double c = norm2(sphere.offset) - room * room;
  if (room <= 0.0 || c >= 0.0) return 0.0;
  const double a = norm2(sphere.velocity) - rate * rate;
  const double b = dot(sphere.offset, sphere.velocity) + room * rate;
  const double root = std::sqrt(std::max(0.0, b * b - a * c));
  if (b + root <= 0.0) return kNoCollision;  // at rest and not growing
  return -c / (b + root);
}

}  // namespace

double pair_collision_time(const GrowingPair& pair) noexcept { return collision_time_of(pair); }
double wall_collision_time(const GrowingSphereWall& contact) noexcept { return wall_time_of(contact); }
double neighbourhood_exit_time(const GrowingSphereInNeighbourhood& sphere) noexcept { return exit_time_of(sphere); }

PairCollision collide_growing_spheres(const Vec3& velocity_i, const Vec3& velocity_j, const Vec3& separation,
                                      double mass_i, double mass_j, double contact_growth_rate) noexcept {
  const Vec3 normal = separation * (1.0 / norm(separation));
  const double normal_velocity = dot(velocity_j - velocity_i, normal);
  // u_n -> 2 sigma' - u_n; the impulse that does it, with the reduced mass.
  const double reduced_mass = mass_i * mass_j / (mass_i + mass_j);
  const double impulse = reduced_mass * 2.0 * (contact_growth_rate - normal_velocity);
  return {velocity_i - normal * (impulse / mass_i), velocity_j + normal * (impulse / mass_j), impulse};
}

// ---- the packer ----

namespace {

constexpr double kPi = std::numbers::pi;

enum class EventKind : std::uint8_t { none, pair, wall, neighbourhood };

// A complete binary tree over the spheres whose every node holds the sphere with the earliest
// event below it (ties to the lower index, for determinism): the earliest event overall is at the
// root, and changing one sphere's event costs log2 N comparisons (Donev et al. 2005, part I,
// keep one event per particle in a heap for the same reason).
class EventTree {
 public:
  void reset(const std::vector<double>* times, std::size_t n) {
    times_ = times;
    sentinel_ = n;  // (*times_)[n] is +inf
    leaves_ = std::bit_ceil(std::max<std::size_t>(n, 1));
    node_.assign(2 * leaves_, sentinel_);
    for (std::size_t i = 0; i < n; ++i) node_[leaves_ + i] = i;
    for (std::size_t k = leaves_ - 1; k >= 1; --k) node_[k] = earlier(node_[2 * k], node_[2 * k + 1]);
  }
  void update(std::size_t i) {
    for (std::size_t k = (leaves_ + i) / 2; k >= 1; k /= 2) {
      const std::size_t best = earlier(node_[2 * k], node_[2 * k + 1]);
      if (node_[k] == best && best != i) break;  // nothing above can change
      node_[k] = best;
    }
  }
  std::size_t top() const noexcept { return node_[1]; }

 private:
  std::size_t earlier(std::size_t a, std::size_t b) const noexcept {
    const double ta = (*times_)[a], tb = (*times_)[b];
    return (ta < tb || (ta == tb && a < b)) ? a : b;
  }
  const std::vector<double>* times_ = nullptr;
  std::size_t sentinel_ = 0;
  std::size_t leaves_ = 1;
  std::vector<std::size_t> node_;
};

// The distinct cells at c - 1, c, c + 1 on one axis: wrapped where periodic, clipped where not.
int neighbour_coordinates(int c, int n, bool periodic, std::array<int, 3>& out) {
  int count = 0;
  for (int dc = -1; dc <= 1; ++dc) {
    int k = c + dc;
    if (periodic) {
      k = (k + n) % n;
    } else if (k < 0 || k >= n) {
      continue;
    }
    bool seen = false;
    for (int m = 0; m < count; ++m) seen = seen || out[static_cast<std::size_t>(m)] == k;
    if (!seen) out[static_cast<std::size_t>(count++)] = k;
  }
  return count;
}

std::string number(double x) { return std::to_string(x); }

double volume_sum_of_cubes(std::span<const double> d) {
  double sum = 0.0;
  for (double x : d) sum += x * x * x;
  return sum;
}

}  // namespace

struct LsPacker::Engine {
  // ---- fixed for the run ----
  LsOptions options;
  std::size_t n = 0;
  double length_unit_m = 0.0;          // l
  std::array<double, 3> length{};      // box lengths / l
  std::array<double, 3> half_length{};
  std::array<bool, 3> periodic{};
  std::vector<double> diameter;        // d_i = D_i / D
  double max_diameter = 0.0;
  double scale_rate = 0.0;             // ds/dt = gamma / <d>
  double phi_per_scale_cubed = 0.0;    // phi = this * s^3 (the box volume is N l^3)
  double target_scale = 0.0;           // s at the target packing fraction, or +inf
  std::size_t collisions_per_window = 1;

  // ---- cells over the neighbourhoods' anchors, no narrower than the widest neighbourhood ----
  std::array<int, 3> cells{1, 1, 1};
  std::array<double, 3> cell_width{};
  std::vector<int> neighbour_cell;        // 27 slots per cell, -1 past the distinct ones
  std::vector<int> cell_head;             // first sphere of each cell, -1 if empty
  std::vector<int> cell_next, cell_prev;  // doubly linked lists, so a sphere leaves in O(1)
  std::vector<std::array<int, 3>> cell_coordinate;

  // ---- bounding neighbourhoods: sphere i stays inside the ball of radius
  // neighbourhood_radius[i] about anchor[i]; its neighbours are the spheres whose balls overlap
  // its own (symmetric lists) ----
  std::vector<Vec3> anchor;
  std::vector<double> neighbourhood_radius;
  std::vector<std::vector<std::uint32_t>> neighbours;

  // ---- dynamics: sphere i is at sphere[i].position at time sphere[i].local_time (Donev et al.'s
  // delayed updates: a sphere is moved only at its own events). One cache line per sphere: a
  // prediction reads all of it for every neighbour. ----
  struct alignas(64) Sphere {
    Vec3 position;
    double local_time = 0.0;
    Vec3 velocity;
    double diameter = 0.0;  // d_i
  };
  std::vector<Sphere> sphere;
  double window_start_scale = 0.0;  // s at now = 0; the clock restarts at every window
  double now = 0.0;
  double total_time = 0.0;          // at now = 0

  // ---- one event per sphere ----
  std::vector<double> event_time;   // n + 1 entries, the last +inf for the tree's padding
  std::vector<EventKind> event_kind;
  std::vector<int> event_detail;    // pair: the partner; wall: 2 axis + (0 low, 1 high)
  EventTree tree;
  bool events_stale = true;

  // ---- counters and the window's sums ----
  std::uint64_t events = 0;
  std::uint64_t collisions = 0;
  std::uint64_t windows = 0;
  std::size_t window_collisions = 0;
  double virial = 0.0;            // sum sigma J (pairs) + r J (walls)
  double kinetic_integral = 0.0;  // integral of sum m v^2 dt over the window
  double sum_v2 = 0.0;            // sum m v^2 now
  double kinetic_since = 0.0;     // when kinetic_integral was last brought up to date
  double reduced_pressure = 0.0;  // of the last window
  double last_temperature = 1.0;

  explicit Engine(LsOptions opts) : options(std::move(opts)) { set_up(); }

  // ---- set-up ----

  void set_up() {
    const LsOptions& o = options;
    n = o.relative_diameters.size();
    if (n == 0) throw std::invalid_argument("LsOptions.relative_diameters: no spheres");
    if (n >= std::numeric_limits<std::uint32_t>::max() / 2)
      throw std::invalid_argument("LsOptions.relative_diameters: too many spheres");
    for (double d : o.relative_diameters)
      if (!(d > 0.0) || !std::isfinite(d))
        throw std::invalid_argument("LsOptions.relative_diameters: every diameter must be positive and finite");
    if (!(o.growth_rate >= 0.0) || !std::isfinite(o.growth_rate))
      throw std::invalid_argument("LsOptions.growth_rate must be >= 0 and finite, got " + number(o.growth_rate));
    if (!(o.initial_packing_fraction > 0.0 && o.initial_packing_fraction < 0.38))
      throw std::invalid_argument("LsOptions.initial_packing_fraction must lie in (0, 0.38) (random sequential "
                                  "addition jams near 0.38), got " + number(o.initial_packing_fraction));
    if (o.target_packing_fraction != 0.0 &&
        !(o.target_packing_fraction > o.initial_packing_fraction && o.target_packing_fraction < 1.0))
      throw std::invalid_argument("LsOptions.target_packing_fraction must be 0 (until jammed) or lie between "
                                  "initial_packing_fraction and 1, got " + number(o.target_packing_fraction));
    if (!(o.jamming_pressure > 1.0))
      throw std::invalid_argument("LsOptions.jamming_pressure must exceed 1 (the ideal gas), got " +
                                  number(o.jamming_pressure));
    if (!(o.collisions_per_sphere_per_window > 0.0) || !std::isfinite(o.collisions_per_sphere_per_window))
      throw std::invalid_argument("LsOptions.collisions_per_sphere_per_window must be positive");
    if (!(o.neighbour_skin > 0.0) || !std::isfinite(o.neighbour_skin))
      throw std::invalid_argument("LsOptions.neighbour_skin must be positive, got " + number(o.neighbour_skin));
    if (!(o.output_reference_diameter_m >= 0.0) || !std::isfinite(o.output_reference_diameter_m))
      throw std::invalid_argument("LsOptions.output_reference_diameter_m must be >= 0 (0: keep the box)");
    const Vec3 box_length = o.box.length();
    for (int axis = 0; axis < 3; ++axis)
      if (!(bed::coordinate(box_length, axis) > 0.0) || !std::isfinite(bed::coordinate(box_length, axis)))
        throw std::invalid_argument("LsOptions.box: every axis needs hi > lo");

    length_unit_m = std::cbrt(o.box.volume() / static_cast<double>(n));
    for (int axis = 0; axis < 3; ++axis) {
      const auto a = static_cast<std::size_t>(axis);
      length[a] = bed::coordinate(box_length, axis) / length_unit_m;
      half_length[a] = 0.5 * length[a];
      periodic[a] = o.box.periodic[a];
    }
    diameter = o.relative_diameters;
    max_diameter = *std::max_element(diameter.begin(), diameter.end());
    const double mean_diameter = std::accumulate(diameter.begin(), diameter.end(), 0.0) / static_cast<double>(n);
    scale_rate = o.growth_rate / mean_diameter;
    phi_per_scale_cubed = kPi / 6.0 * volume_sum_of_cubes(diameter) / static_cast<double>(n);
    target_scale = o.target_packing_fraction > 0.0 ? scale_at(o.target_packing_fraction)
                                                   : std::numeric_limits<double>::infinity();
    collisions_per_window = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::llround(o.collisions_per_sphere_per_window * static_cast<double>(n))));
    set_up_cells();
  }

  double scale_at(double packing_fraction) const { return std::cbrt(packing_fraction / phi_per_scale_cubed); }
  double packing_fraction_at(double s) const { return phi_per_scale_cubed * s * s * s; }
  double scale_now() const { return window_start_scale + scale_rate * now; }
  double skin_now() const { return options.neighbour_skin * scale_now(); }

  // Cells no narrower than the widest neighbourhood at the packing fraction where growth must
  // stop: the target, or 1, which no set of non-overlapping spheres reaches. Then every pair of
  // overlapping neighbourhoods lies in the same or adjacent cells for the whole run, and the grid
  // never changes.
  void set_up_cells() {
    const double final_fraction = options.target_packing_fraction > 0.0 ? options.target_packing_fraction : 1.0;
    double min_width = (max_diameter + 2.0 * options.neighbour_skin) * scale_at(final_fraction);
    const double max_cells = 8.0 * static_cast<double>(n) + 64.0;
    for (;;) {
      double total = 1.0;
      for (std::size_t a = 0; a < 3; ++a) {
        cells[a] = std::max(1, static_cast<int>(std::floor(length[a] / min_width)));
        total *= cells[a];
      }
      if (total <= max_cells) break;
      min_width *= 1.25;  // sparse spheres: coarser cells rather than memory
    }
    for (std::size_t a = 0; a < 3; ++a) {
      if (periodic[a] && cells[a] < 3)
        throw std::invalid_argument("LsOptions.box: periodic axis " + std::string(1, "xyz"[a]) + " is " +
                                    number(length[a] * length_unit_m) +
                                    " m long, under 3 neighbourhood widths at the final packing fraction (" +
                                    number(3.0 * min_width * length_unit_m) +
                                    " m); enlarge the box or use more spheres");
      cell_width[a] = length[a] / cells[a];
    }
    const std::size_t cell_count = static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) *
                                   static_cast<std::size_t>(cells[2]);
    neighbour_cell.assign(27 * cell_count, -1);
    for (int cz = 0; cz < cells[2]; ++cz)
      for (int cy = 0; cy < cells[1]; ++cy)
        for (int cx = 0; cx < cells[0]; ++cx) {
          std::array<int, 3> nx{}, ny{}, nz{};
          const int kx = neighbour_coordinates(cx, cells[0], periodic[0], nx);
          const int ky = neighbour_coordinates(cy, cells[1], periodic[1], ny);
          const int kz = neighbour_coordinates(cz, cells[2], periodic[2], nz);
          std::size_t slot = 27 * flat_cell({cx, cy, cz});
          for (int iz = 0; iz < kz; ++iz)
            for (int iy = 0; iy < ky; ++iy)
              for (int ix = 0; ix < kx; ++ix)
                neighbour_cell[slot++] = static_cast<int>(flat_cell({nx[static_cast<std::size_t>(ix)],
                                                                     ny[static_cast<std::size_t>(iy)],
                                                                     nz[static_cast<std::size_t>(iz)]}));
        }
    cell_head.assign(cell_count, -1);
    cell_next.assign(n, -1);
    cell_prev.assign(n, -1);
    cell_coordinate.assign(n, {0, 0, 0});
    anchor.assign(n, Vec3{});
    neighbourhood_radius.assign(n, 0.0);
    neighbours.assign(n, {});
  }

  std::size_t flat_cell(const std::array<int, 3>& c) const noexcept {
    return static_cast<std::size_t>(c[0]) +
           static_cast<std::size_t>(cells[0]) * (static_cast<std::size_t>(c[1]) +
                                                 static_cast<std::size_t>(cells[1]) * static_cast<std::size_t>(c[2]));
  }

  std::array<int, 3> cell_of(const Vec3& p) const noexcept {
    std::array<int, 3> c{};
    for (std::size_t a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor(bed::coordinate(p, static_cast<int>(a)) / cell_width[a])), 0,
                        cells[a] - 1);
    return c;
  }

  void insert_into_cell(std::size_t i) {
    const std::size_t c = flat_cell(cell_coordinate[i]);
    const int head = cell_head[c];
    cell_next[i] = head;
    cell_prev[i] = -1;
    if (head >= 0) cell_prev[static_cast<std::size_t>(head)] = static_cast<int>(i);
    cell_head[c] = static_cast<int>(i);
  }

  void remove_from_cell(std::size_t i) {
    const int next = cell_next[i], prev = cell_prev[i];
    if (prev >= 0) {
      cell_next[static_cast<std::size_t>(prev)] = next;
    } else {
      cell_head[flat_cell(cell_coordinate[i])] = next;
    }
    if (next >= 0) cell_prev[static_cast<std::size_t>(next)] = prev;
  }

  bool neighbourhoods_overlap(std::size_t i, std::size_t j) const noexcept {
    const double reach = neighbourhood_radius[i] + neighbourhood_radius[j];
    return norm2(minimum_image(anchor[j] - anchor[i])) < reach * reach;
  }

  template <class Visit>
  void for_each_sphere_near_anchor(std::size_t i, Visit&& visit) const {
    const std::size_t slot = 27 * flat_cell(cell_coordinate[i]);
    for (std::size_t k = slot; k < slot + 27 && neighbour_cell[k] >= 0; ++k)
      for (int j = cell_head[static_cast<std::size_t>(neighbour_cell[k])]; j >= 0;
           j = cell_next[static_cast<std::size_t>(j)])
        if (static_cast<std::size_t>(j) != i) visit(static_cast<std::size_t>(j));
  }

  // Every neighbourhood anew, from the positions alone: the same whether the run went on or was
  // resumed from a state.
  void rebuild_all_neighbourhoods() {
    const double s = scale_now(), skin = skin_now();
    std::fill(cell_head.begin(), cell_head.end(), -1);
    for (std::size_t k = n; k-- > 0;) {
      anchor[k] = sphere[k].position;
      neighbourhood_radius[k] = 0.5 * sphere[k].diameter * s + skin;
      cell_coordinate[k] = cell_of(anchor[k]);
      insert_into_cell(k);
      neighbours[k].clear();
    }
    for (std::size_t i = 0; i < n; ++i)
      for_each_sphere_near_anchor(i, [&](std::size_t j) {
        if (j > i && neighbourhoods_overlap(i, j)) {
          neighbours[i].push_back(static_cast<std::uint32_t>(j));
          neighbours[j].push_back(static_cast<std::uint32_t>(i));
        }
      });
  }

  // Sphere i (at now, wrapped) gets a new neighbourhood about where it is.
  void rebuild_neighbourhood(std::size_t i) {
    for (std::uint32_t k : neighbours[i]) {
      auto& theirs = neighbours[k];
      const auto at = std::find(theirs.begin(), theirs.end(), static_cast<std::uint32_t>(i));
      *at = theirs.back();
      theirs.pop_back();
    }
    neighbours[i].clear();
    anchor[i] = sphere[i].position;
    neighbourhood_radius[i] = 0.5 * sphere[i].diameter * scale_now() + skin_now();
    const std::array<int, 3> c = cell_of(anchor[i]);
    if (c != cell_coordinate[i]) {
      remove_from_cell(i);
      cell_coordinate[i] = c;
      insert_into_cell(i);
    }
    for_each_sphere_near_anchor(i, [&](std::size_t j) {
      if (neighbourhoods_overlap(i, j)) {
        neighbours[i].push_back(static_cast<std::uint32_t>(j));
        neighbours[j].push_back(static_cast<std::uint32_t>(i));
      }
    });
  }

  void wrap(Vec3& p) const noexcept {
    for (std::size_t a = 0; a < 3; ++a) {
      if (!periodic[a]) continue;
      double& x = bed::coordinate(p, static_cast<int>(a));
      x -= length[a] * std::floor(x / length[a]);
      if (x >= length[a]) x -= length[a];  // a tiny negative x rounds up to exactly length
    }
  }

  // Random sequential addition at the initial packing fraction, largest spheres first (they are
  // the hardest to place), then Gaussian velocities with zero total momentum at kT = 1.
  void place_randomly() {
    std::mt19937_64 rng(options.seed);
    const double s = scale_at(options.initial_packing_fraction);
    sphere.assign(n, Sphere{});
    for (std::size_t i = 0; i < n; ++i) sphere[i].diameter = diameter[i];
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return diameter[a] > diameter[b]; });

    std::array<int, 3> grid{};
    std::array<double, 3> grid_width{};
    std::size_t grid_cells = 1;
    for (std::size_t a = 0; a < 3; ++a) {
      const double most = std::cbrt(8.0 * static_cast<double>(n) + 64.0);  // sparse: coarser cells
      grid[a] = std::clamp(static_cast<int>(std::floor(length[a] / (max_diameter * s))), 1, static_cast<int>(most));
      grid_width[a] = length[a] / grid[a];
      grid_cells *= static_cast<std::size_t>(grid[a]);
    }
    std::vector<std::vector<std::size_t>> placed(grid_cells);
    auto grid_coordinate = [&](const Vec3& p, std::size_t a) {
      return std::clamp(static_cast<int>(std::floor(bed::coordinate(p, static_cast<int>(a)) / grid_width[a])), 0,
                        grid[a] - 1);
    };
    auto grid_flat = [&](int x, int y, int z) {
      return static_cast<std::size_t>(x) +
             static_cast<std::size_t>(grid[0]) *
                 (static_cast<std::size_t>(y) + static_cast<std::size_t>(grid[1]) * static_cast<std::size_t>(z));
    };
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    constexpr int kAttemptsPerSphere = 100000;
    for (std::size_t i : order) {
      const double radius = 0.5 * diameter[i] * s;
      bool done = false;
      for (int attempt = 0; attempt < kAttemptsPerSphere && !done; ++attempt) {
        Vec3 p;
        for (std::size_t a = 0; a < 3; ++a) {
          const double u = unit(rng);
          if (periodic[a]) {
            bed::coordinate(p, static_cast<int>(a)) = u * length[a];
          } else {
            if (length[a] <= 2.0 * radius)
              throw std::invalid_argument("LsOptions.box: a bounded axis is shorter than a sphere at the initial "
                                          "packing fraction");
            bed::coordinate(p, static_cast<int>(a)) = radius + u * (length[a] - 2.0 * radius);
          }
        }
        wrap(p);  // u * length can round up to length
        const std::array<int, 3> c{grid_coordinate(p, 0), grid_coordinate(p, 1), grid_coordinate(p, 2)};
        std::array<int, 3> nx{}, ny{}, nz{};
        const int kx = neighbour_coordinates(c[0], grid[0], periodic[0], nx);
        const int ky = neighbour_coordinates(c[1], grid[1], periodic[1], ny);
        const int kz = neighbour_coordinates(c[2], grid[2], periodic[2], nz);
        bool overlaps = false;
        for (int iz = 0; iz < kz && !overlaps; ++iz)
          for (int iy = 0; iy < ky && !overlaps; ++iy)
            for (int ix = 0; ix < kx && !overlaps; ++ix)
              for (std::size_t j : placed[grid_flat(nx[static_cast<std::size_t>(ix)], ny[static_cast<std::size_t>(iy)],
                                                    nz[static_cast<std::size_t>(iz)])]) {
                const double contact = 0.5 * (diameter[i] + diameter[j]) * s;
                if (norm2(minimum_image(sphere[j].position - p)) < contact * contact) {
                  overlaps = true;
                  break;
                }
              }
        if (overlaps) continue;
        sphere[i].position = p;
        placed[grid_flat(c[0], c[1], c[2])].push_back(i);
        done = true;
      }
      if (!done)
        throw std::runtime_error("random sequential addition could not place sphere " + std::to_string(i) +
                                 " at packing fraction " + number(options.initial_packing_fraction) +
                                 "; lower LsOptions.initial_packing_fraction");
    }

    std::normal_distribution<double> gaussian(0.0, 1.0);
    Vec3 mean;
    for (auto& sp : sphere) {
      sp.velocity = {gaussian(rng), gaussian(rng), gaussian(rng)};
      mean += sp.velocity;
    }
    mean *= 1.0 / static_cast<double>(n);
    double v2 = 0.0;
    for (auto& sp : sphere) {
      sp.velocity -= mean;
      v2 += norm2(sp.velocity);
    }
    if (v2 > 0.0) {
      const double to_unit_temperature = std::sqrt(3.0 * static_cast<double>(n) / v2);
      for (auto& sp : sphere) sp.velocity *= to_unit_temperature;
    }
    window_start_scale = s;
    start_dynamics();
  }

  void take_state(const LsState& st) {
    if (st.position.size() != n || st.velocity.size() != n)
      throw std::invalid_argument("LsState: " + std::to_string(st.position.size()) + " positions and " +
                                  std::to_string(st.velocity.size()) + " velocities for " + std::to_string(n) +
                                  " spheres");
    if (!(std::abs(st.length_unit_m - length_unit_m) <= 1e-12 * length_unit_m))
      throw std::invalid_argument("LsState: length unit " + number(st.length_unit_m) + " m, but these options give " +
                                  number(length_unit_m) + " m (another box or number of spheres)");
    if (!(st.scale > 0.0) || !std::isfinite(st.scale)) throw std::invalid_argument("LsState: scale must be positive");
    if (st.scale > target_scale * (1.0 + 1e-12))
      throw std::invalid_argument("LsState: already past the target packing fraction");
    for (std::size_t i = 0; i < n; ++i)
      for (int axis = 0; axis < 3; ++axis) {
        const auto a = static_cast<std::size_t>(axis);
        const double x = bed::coordinate(st.position[i], axis);
        const double slack = 0.5 * diameter[i] * st.scale * (1.0 - 1e-9);
        const bool inside = periodic[a] ? (x >= 0.0 && x < length[a]) : (x >= slack && x <= length[a] - slack);
        if (!inside || !std::isfinite(bed::coordinate(st.velocity[i], axis)))
          throw std::invalid_argument("LsState: sphere " + std::to_string(i) + " lies outside the box");
      }
    sphere.assign(n, Sphere{});
    for (std::size_t i = 0; i < n; ++i) sphere[i] = {st.position[i], 0.0, st.velocity[i], diameter[i]};
    window_start_scale = st.scale;
    total_time = st.time;
    reduced_pressure = st.reduced_pressure;
    events = st.events;
    collisions = st.collisions;
    windows = st.windows;
    start_dynamics();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t j : neighbours[i]) {
        const double contact = 0.5 * (sphere[i].diameter + sphere[j].diameter) * st.scale;
        if (norm(minimum_image(sphere[j].position - sphere[i].position)) < contact * (1.0 - 1e-9))
          throw std::invalid_argument("LsState: spheres " + std::to_string(i) + " and " + std::to_string(j) +
                                      " overlap");
      }
  }

  void start_dynamics() {
    for (auto& sp : sphere) sp.local_time = 0.0;
    event_time.assign(n + 1, std::numeric_limits<double>::infinity());
    event_kind.assign(n, EventKind::none);
    event_detail.assign(n, -1);
    now = 0.0;
    rebuild_all_neighbourhoods();
    reset_window();
    events_stale = true;
  }

  void reset_window() {
    window_collisions = 0;
    virial = 0.0;
    kinetic_integral = 0.0;
    kinetic_since = 0.0;
    sum_v2 = 0.0;
    for (const auto& sp : sphere) sum_v2 += norm2(sp.velocity);
  }

  // ---- geometry at the current time ----

  // Centres stay within a neighbourhood of an anchor in the box, so differences are under 1.5
  // box lengths and one shift finds the nearest image.
  Vec3 minimum_image(Vec3 d) const noexcept {
    for (std::size_t a = 0; a < 3; ++a) {
      if (!periodic[a]) continue;
      double& c = bed::coordinate(d, static_cast<int>(a));
      if (c > half_length[a]) {
        c -= length[a];
      } else if (c < -half_length[a]) {
        c += length[a];
      }
    }
    return d;
  }

  void advance(std::size_t i) noexcept {
    sphere[i].position += sphere[i].velocity * (now - sphere[i].local_time);
    sphere[i].local_time = now;
  }

  Vec3 position_now(std::size_t j) const noexcept { return sphere[j].position + sphere[j].velocity * (now - sphere[j].local_time); }

  // Sphere i must be at now.
  GrowingPair pair_now(std::size_t i, std::size_t j, double s) const noexcept {
    const double mean_d = 0.5 * (sphere[i].diameter + sphere[j].diameter);
    return {minimum_image(position_now(j) - sphere[i].position), sphere[j].velocity - sphere[i].velocity, mean_d * s,
            mean_d * scale_rate};
  }

  GrowingSphereWall wall_now(std::size_t i, int axis, int side) const noexcept {
    const double x = bed::coordinate(sphere[i].position, axis);
    const double v = bed::coordinate(sphere[i].velocity, axis);
    const double half_d = 0.5 * sphere[i].diameter;
    const double far_wall = length[static_cast<std::size_t>(axis)];
    return side == 0 ? GrowingSphereWall{x, -v, half_d * scale_now(), half_d * scale_rate}
                     : GrowingSphereWall{far_wall - x, v, half_d * scale_now(), half_d * scale_rate};
  }

  // ---- events ----

  void set_event(std::size_t i, double t, EventKind kind, int detail) {
    event_time[i] = t;
    event_kind[i] = kind;
    event_detail[i] = detail;
    tree.update(i);
  }

  // Sphere i's earliest event from now: leaving its neighbourhood, meeting a wall, or meeting a
  // neighbour. A neighbour j is taken only if the meeting comes no later than j's own next event;
  // otherwise j acts first and predicts again, and then finds i (Donev et al. 2005, part I).
  // Taking j makes the pair event j's too; j's former partner is left with an event that
  // names j, which is found stale when it comes up (is_valid_pair) and predicted afresh.
  void predict(std::size_t i) {
    advance(i);
    const double s = scale_now();
    const double radius = 0.5 * sphere[i].diameter * s;
    const double radius_rate = 0.5 * sphere[i].diameter * scale_rate;
    double best = now + exit_time_of({minimum_image(sphere[i].position - anchor[i]), sphere[i].velocity,
                                                 neighbourhood_radius[i] - radius, radius_rate});
    EventKind kind = EventKind::neighbourhood;
    int detail = -1;
    for (int axis = 0; axis < 3; ++axis) {
      if (periodic[static_cast<std::size_t>(axis)]) continue;
      for (int side = 0; side < 2; ++side) {
        const double t = now + wall_time_of(wall_now(i, axis, side));
        if (t < best) {
          best = t;
          kind = EventKind::wall;
          detail = 2 * axis + side;
        }
      }
    }
    for (std::uint32_t j : neighbours[i]) {
      const double t = now + collision_time_of(pair_now(i, j, s));
      if (t < best && t <= event_time[j]) {
        best = t;
        kind = EventKind::pair;
        detail = static_cast<int>(j);
      }
    }
    set_event(i, best, kind, detail);
    if (kind == EventKind::pair) set_event(static_cast<std::size_t>(detail), best, EventKind::pair, static_cast<int>(i));
  }

  bool is_valid_pair(std::size_t i) const noexcept {
    const auto j = static_cast<std::size_t>(event_detail[i]);
    return event_kind[j] == EventKind::pair && event_detail[j] == static_cast<int>(i);
  }

  void update_kinetic_integral() {
    kinetic_integral += sum_v2 * (now - kinetic_since);
    kinetic_since = now;
  }

  void process_pair(std::size_t i, std::size_t j) {
    advance(i);
    advance(j);
    const GrowingPair pair = pair_now(i, j, scale_now());
    // The prediction said "now"; rounding may have the pair a hair past closing, then nothing is
    // exchanged and both predict again.
    if (pair_approach_rate(pair) < 0.0) {
      update_kinetic_integral();
      const double before = norm2(sphere[i].velocity) + norm2(sphere[j].velocity);
      const PairCollision hit =
          collide_growing_spheres(sphere[i].velocity, sphere[j].velocity, pair.separation, 1.0, 1.0, pair.contact_growth_rate);
      sphere[i].velocity = hit.velocity_i;
      sphere[j].velocity = hit.velocity_j;
      sum_v2 += norm2(sphere[i].velocity) + norm2(sphere[j].velocity) - before;
      virial += norm(pair.separation) * hit.impulse;
      ++collisions;
      ++window_collisions;
    }
    predict(i);
    predict(j);
  }

  void process_wall(std::size_t i, int axis, int side) {
    advance(i);
    const GrowingSphereWall wall = wall_now(i, axis, side);
    if (wall.speed_towards_wall + wall.radius_growth_rate > 0.0) {
      update_kinetic_integral();
      const double before = norm2(sphere[i].velocity);
      const double speed = wall_bounce_speed(wall.speed_towards_wall, wall.radius_growth_rate);
      bed::coordinate(sphere[i].velocity, axis) = side == 0 ? -speed : speed;
      sum_v2 += norm2(sphere[i].velocity) - before;
      virial += wall.radius * (wall.speed_towards_wall - speed);  // r J, m = 1
      ++collisions;
      ++window_collisions;
    }
    predict(i);
  }

  void process_neighbourhood_exit(std::size_t i) {
    advance(i);
    wrap(sphere[i].position);
    rebuild_neighbourhood(i);
    predict(i);
  }

  void predict_all() {
    std::fill(event_time.begin(), event_time.end(), std::numeric_limits<double>::infinity());
    std::fill(event_kind.begin(), event_kind.end(), EventKind::none);
    tree.reset(&event_time, n);
    for (std::size_t i = 0; i < n; ++i) predict(i);
    events_stale = false;
  }

  // ---- windows ----

  // Brings every sphere to `until`, closes the window (pressure, thermostat) and restarts the
  // clock, so that event times stay small next to the spacing of events near jamming (Donev et
  // al. 2005, part I). At the target the scale is set to the target's exactly.
  LsProgress close_window(double until, bool at_target) {
    now = until;
    for (std::size_t i = 0; i < n; ++i) advance(i);
    update_kinetic_integral();
    sum_v2 = 0.0;
    for (const auto& sp : sphere) sum_v2 += norm2(sp.velocity);
    if (kinetic_integral > 0.0) reduced_pressure = 1.0 + virial / kinetic_integral;
    last_temperature = sum_v2 / (3.0 * static_cast<double>(n));
    if (sum_v2 > 0.0) {
      // A common factor keeps the total momentum (zero in a periodic box) zero.
      const double to_unit_temperature = std::sqrt(3.0 * static_cast<double>(n) / sum_v2);
      for (auto& sp : sphere) sp.velocity *= to_unit_temperature;
    }
    for (auto& sp : sphere) wrap(sp.position);
    window_start_scale = at_target ? target_scale : scale_now();
    total_time += now;
    now = 0.0;
    for (auto& sp : sphere) sp.local_time = 0.0;
    rebuild_all_neighbourhoods();
    reset_window();
    ++windows;
    events_stale = true;
    return {packing_fraction_at(window_start_scale), reduced_pressure, last_temperature, events, collisions};
  }

  // A stop that holds whatever happens next (the callback's does not: run() may go on after it).
  bool stop_condition(LsStopReason& reason) const {
    if (window_start_scale >= target_scale) {
      reason = LsStopReason::target_packing_fraction;
      return true;
    }
    if (reduced_pressure > options.jamming_pressure) {
      reason = LsStopReason::jammed;
      return true;
    }
    if (events >= options.max_events) {
      reason = LsStopReason::event_cap;
      return true;
    }
    return false;
  }

  LsStopReason run(const LsProgressCallback& progress) {
    LsStopReason reason{};
    if (stop_condition(reason)) return reason;
    if (events_stale) predict_all();
    for (;;) {
      const std::size_t i = tree.top();
      const double t = event_time[i];
      const double target_time = (target_scale - window_start_scale) / scale_rate;  // inf without growth
      bool window_ends = false, at_target = false;
      if (t > target_time) {
        window_ends = at_target = true;
      } else if (!std::isfinite(t)) {
        window_ends = true;  // nothing moves or grows
      } else {
        now = t;
        switch (event_kind[i]) {
          case EventKind::pair:
            if (!is_valid_pair(i)) {
              predict(i);
              continue;  // a stale event: not counted
            }
            process_pair(i, static_cast<std::size_t>(event_detail[i]));
            break;
          case EventKind::wall:
            process_wall(i, event_detail[i] / 2, event_detail[i] % 2);
            break;
          case EventKind::neighbourhood:
            process_neighbourhood_exit(i);
            break;
          case EventKind::none:
            break;
        }
        ++events;
        window_ends = window_collisions >= collisions_per_window || events >= options.max_events;
      }
      if (!window_ends) continue;
      const LsProgress report = close_window(at_target ? target_time : now, at_target);
      const bool go_on = progress ? progress(report) : true;
      if (stop_condition(reason)) return reason;
      if (!std::isfinite(t) && !at_target) return LsStopReason::event_cap;
      if (!go_on) return LsStopReason::callback;
      predict_all();
    }
  }

  // ---- results ----

  LsState state() const {
    LsState st;
    st.length_unit_m = length_unit_m;
    st.position.reserve(n);
    st.velocity.reserve(n);
    for (const auto& sp : sphere) {
      st.position.push_back(sp.position);
      st.velocity.push_back(sp.velocity);
    }
    st.scale = window_start_scale;
    st.time = total_time;
    st.reduced_pressure = reduced_pressure;
    st.events = events;
    st.collisions = collisions;
    st.windows = windows;
    return st;
  }

  bed::Bed bed() const {
    const double s = window_start_scale;
    const double to_output =
        options.output_reference_diameter_m > 0.0 ? options.output_reference_diameter_m / (s * length_unit_m) : 1.0;
    const double metres = length_unit_m * to_output;
    bed::Bed out;
    out.box = options.box;
    out.box.hi = out.box.lo + options.box.length() * to_output;
    out.reference_diameter_m = s * metres;
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      out.add(static_cast<std::int64_t>(i), 0, out.box.lo + sphere[i].position * metres,
              0.5 * sphere[i].diameter * s * metres);
    wrap_into_box(out);
    return out;
  }
};

LsPacker::LsPacker(LsOptions options) : engine_(std::make_unique<Engine>(std::move(options))) {
  engine_->place_randomly();
}

LsPacker::LsPacker(LsOptions options, LsState state) : engine_(std::make_unique<Engine>(std::move(options))) {
  engine_->take_state(state);
}

LsPacker::LsPacker(LsPacker&&) noexcept = default;
LsPacker& LsPacker::operator=(LsPacker&&) noexcept = default;
LsPacker::~LsPacker() = default;

LsResult LsPacker::run(const LsProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  LsResult result;
  result.stop_reason = engine_->run(progress);
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.bed = engine_->bed();
  result.packing_fraction = packing_fraction();
  result.reduced_pressure = engine_->reduced_pressure;
  result.events = engine_->events;
  result.collisions = engine_->collisions;
  return result;
}

LsState LsPacker::state() const { return engine_->state(); }
bed::Bed LsPacker::bed() const { return engine_->bed(); }
double LsPacker::packing_fraction() const noexcept {
  return engine_->packing_fraction_at(engine_->window_start_scale);
}

LsResult generate_ls_packing(const LsOptions& options, const LsProgressCallback& progress) {
  LsPacker packer(options);
  return packer.run(progress);
}

bed::Box box_for_packing_fraction(std::span<const double> relative_diameters, const LsBoxRequest& request) {
  if (relative_diameters.empty()) throw std::invalid_argument("box_for_packing_fraction: no spheres");
  if (!(request.reference_diameter_m > 0.0) || !(request.side_over_diameter > 0.0) ||
      !(request.packing_fraction > 0.0 && request.packing_fraction < 1.0))
    throw std::invalid_argument("box_for_packing_fraction: the diameter and side must be positive and the packing "
                                "fraction in (0, 1)");
  const double d = request.reference_diameter_m;
  const double side = request.side_over_diameter * d;
  const double sphere_volume = kPi / 6.0 * volume_sum_of_cubes(relative_diameters) * d * d * d;
  const double height = sphere_volume / (request.packing_fraction * side * side);
  bed::Box box;
  box.lo = {0.0, 0.0, 0.0};
  box.hi = {side, side, height};
  box.periodic = {true, true, !request.walls_in_z};
  return box;
}

}  // namespace poresift::packing
