#include "poresift/dem/simulation.hpp"

#include "simulation_impl.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/hertz.hpp"

namespace poresift::dem {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Systems with fewer moving particles than this step on one thread (Simulation::step).
constexpr std::size_t kMinParallelParticles = 512;

// The laws' coefficients and switches, for the batched law (contact_batch).
inline bool finite(const Vec3& v) noexcept { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Wraps one coordinate into [lo, lo + len): particles move far less than a box per step, so one
// conditional shift suffices (then a guard for rounding onto hi).
std::string format_vec(const Vec3& v) {
  std::ostringstream s;
  s.precision(6);
  s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return s.str();
}

// The guard's fraction for messages: the configured one, or the default when the guard is off.
double guard_fraction(const SimulationConfig& c) noexcept {
  return std::isfinite(c.max_time_step_fraction) ? c.max_time_step_fraction : 0.2;
}

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("dem::Simulation: " + what); }

// v[a] = old v[from[a]].
template <class T>
void gather_into(std::vector<T>& v, const std::vector<std::uint32_t>& from) {
  const std::vector<T> old = v;
  for (std::size_t a = 0; a < from.size(); ++a) v[a] = old[from[a]];
}
// The same for per-(particle, wall) slots p * walls + w.
template <class T>
void gather_slots(std::vector<T>& v, const std::vector<std::uint32_t>& from, std::size_t walls) {
  const std::vector<T> old = v;
  for (std::size_t a = 0; a < from.size(); ++a)
    for (std::size_t w = 0; w < walls; ++w) v[a * walls + w] = old[from[a] * walls + w];
}

}  // namespace

Simulation::Impl::Impl(Particles particles, std::vector<contact::Material> materials, std::vector<Wall> walls,
                       bed::Box box, SimulationConfig config)
    : config_(config), box_(box), particles_(std::move(particles)), materials_(std::move(materials)),
      walls_(std::move(walls)) {
  validate_and_prepare();
  // Forces at t = 0, serially (the loops are orphaned worksharing constructs); the history gains
  // no displacement (dt = 0).
  reset_thread_slots(1);
  for (std::size_t wi = 0; wi < walls_.size(); ++wi) planes_[wi] = plane_of(walls_[wi]);
  prepare_split(1);
  forces(0.0, false);
  if (const std::size_t bad = first_non_finite(); bad != std::numeric_limits<std::size_t>::max()) throw_non_finite(bad);
  window_reference_j_ = std::max({kinetic_energy().total(), elastic_energy(), energy_floor_j()});
}

void Simulation::Impl::validate_and_prepare() {
  const std::size_t n = particles_.size();
  material_count_ = materials_.size();
  if (material_count_ == 0) refuse("no materials given");
  for (std::size_t m = 0; m < material_count_; ++m) {
    const std::string problem = contact::validate_material(materials_[m]);
    if (!problem.empty()) refuse("material " + std::to_string(m) + ": " + problem);
  }
  if (!(config_.skin_m > 0.0) || !std::isfinite(config_.skin_m)) refuse("skin_m must be finite and > 0");
  if (const std::string problem =
          std::visit([](const auto& q) { return contact::law_of<std::decay_t<decltype(q)>>::validate(q); }, config_.law);
      !problem.empty())
    refuse(problem);
  if (!(config_.blowup_energy_factor > 1.0)) refuse("blowup_energy_factor must be > 1");
  try {
    isa_ = simd::resolve(config_.isa);
  } catch (const std::invalid_argument& e) {
    refuse(e.what());
  }
  for (int a = 0; a < 3; ++a) {
    if (box_.periodic[static_cast<std::size_t>(a)] && !(box_.length(a) > 0.0 && std::isfinite(box_.length(a))))
      refuse("periodic axis " + std::to_string(a) + " has non-positive length");
  }
  // Each particle.
  const auto check_size = [&](std::size_t got, const char* name) {
    if (got != n) refuse(std::string("particle array ") + name + " has the wrong length");
  };
  check_size(particles_.velocity_m_s.size(), "velocity_m_s");
  check_size(particles_.angular_velocity_rad_s.size(), "angular_velocity_rad_s");
  check_size(particles_.radius_m.size(), "radius_m");
  check_size(particles_.mass_kg.size(), "mass_kg");
  check_size(particles_.inertia_kg_m2.size(), "inertia_kg_m2");
  check_size(particles_.material.size(), "material");
  check_size(particles_.group.size(), "group");
  particles_.force_n.assign(n, Vec3{});
  particles_.torque_n_m.assign(n, Vec3{});
  double max_radius = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string who = "particle " + std::to_string(i) + ": ";
    if (!finite(particles_.position_m[i]) || !finite(particles_.velocity_m_s[i]) ||
        !finite(particles_.angular_velocity_rad_s[i]))
      refuse(who + "position and velocities must be finite");
    if (!(particles_.radius_m[i] > 0.0) || !std::isfinite(particles_.radius_m[i])) refuse(who + "radius must be > 0");
    if (!(particles_.mass_kg[i] > 0.0) || !std::isfinite(particles_.mass_kg[i])) refuse(who + "mass must be > 0");
    if (!(particles_.inertia_kg_m2[i] > 0.0) || !std::isfinite(particles_.inertia_kg_m2[i]))
      refuse(who + "moment of inertia must be > 0");
    if (particles_.material[i] >= material_count_) refuse(who + "material index out of range");
    if (particles_.group[i] >= particles_.groups.size()) refuse(who + "group index out of range");
    max_radius = std::max(max_radius, particles_.radius_m[i]);
  }
  // Minimum image is unique only if no pair can interact through two images: L/2 > cutoff.
  const double cutoff = 2.0 * max_radius + config_.skin_m;
  for (int a = 0; a < 3; ++a) {
    if (box_.periodic[static_cast<std::size_t>(a)] && !(0.5 * box_.length(a) > cutoff)) {
      std::ostringstream s;
      s << "periodic axis " << a << " is " << box_.length(a) << " m long; it must exceed twice the largest cutoff "
        << "2 r_max + skin = " << cutoff << " m";
      refuse(s.str());
    }
  }
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    const std::string problem = validate_wall(walls_[w], box_, material_count_);
    if (!problem.empty()) refuse("wall " + std::to_string(w) + ": " + problem);
    if (walls_[w].motion == WallMotion::fixed) walls_[w].velocity_m_s = 0.0;
    if (walls_[w].motion == WallMotion::servo) has_servo_ = true;
  }

  // Pair tables, per ordered pair of materials, of the configured law.
  std::visit(
      [&](const auto& q) {
        using Law = contact::law_of<std::decay_t<decltype(q)>>;
        const contact::LawOptions options{config_.coulomb_limit, config_.limit_force, config_.tangential_damping};
        contact::ContactLaws::Table<Law> table;
        table.pairs.resize(material_count_ * material_count_);
        for (std::size_t a = 0; a < material_count_; ++a)
          for (std::size_t b = 0; b < material_count_; ++b)
            table.pairs[a * material_count_ + b] = Law::make_pair(materials_[a], materials_[b], q, options);
        pair_table_ = std::move(table);
      },
      config_.law);

  // Time step.
  time_report_ = estimate_time_step(particles_, materials_, walls_, config_.impact_speed_m_s, pair_table_);
  if (!(config_.dt_s > 0.0) || !std::isfinite(config_.dt_s)) refuse("dt_s must be finite and > 0");
  if (std::isfinite(config_.max_time_step_fraction)) {
    try {
      check_time_step(config_.dt_s, time_report_, config_.max_time_step_fraction);
    } catch (const std::invalid_argument& e) {
      refuse(e.what());
    }
  }

  // Masses and the moving set; frozen particles hold still.
  contact_mass_.resize(n);
  inv_mass_.resize(n);
  inv_inertia_.resize(n);
  mobile_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (particles_.frozen(i)) {
      contact_mass_[i] = kInf;
      inv_mass_[i] = 0.0;
      inv_inertia_[i] = 0.0;
      particles_.velocity_m_s[i] = Vec3{};
      particles_.angular_velocity_rad_s[i] = Vec3{};
    } else {
      contact_mass_[i] = particles_.mass_kg[i];
      inv_mass_[i] = 1.0 / particles_.mass_kg[i];
      inv_inertia_[i] = 1.0 / particles_.inertia_kg_m2[i];
      mobile_.push_back(static_cast<std::uint32_t>(i));
    }
  }
  // The first evaluation (the constructor's, dt = 0) reads the given velocities.
  half_step_velocity_ = particles_.velocity_m_s;
  half_step_angular_velocity_ = particles_.angular_velocity_rad_s;

  // Wrap, then the first neighbour list.
  for (auto& x : particles_.position_m) {
    for (int a = 0; a < 3; ++a) {
      if (!box_.periodic[static_cast<std::size_t>(a)]) continue;
      double& c = bed::coordinate(x, a);
      const double lo = bed::coordinate(box_.lo, a);
      const double len = box_.length(a);
      c -= len * std::floor((c - lo) / len);
      if (c >= lo + len) c = lo;
    }
  }
  image_ = MinimumImage(box_);
  neighbors_ = NeighborList(config_.skin_m);
  neighbors_.build(box_, particles_.position_m, particles_.radius_m, particles_.group, particles_.groups);
  resize_pair_arrays();
  wall_history_.assign(n * walls_.size(), Vec3{});
  wall_force_on_particle_.assign(n * walls_.size(), Vec3{});
  wall_touching_.assign(n * walls_.size(), 0);
  accumulated_force_.assign(n, Vec3{});
  accumulated_torque_.assign(n, Vec3{});
  planes_.resize(walls_.size());

  // The given order, kept for particles(); then the spatial order.
  user_ = particles_;
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  rank_ = order_;
  sorting_ = config_.spatial_sort_period_steps > 0 && !mobile_.empty() &&
             mobile_.size() >= config_.spatial_sort_min_particles;
  if (sorting_) apply_order(spatial_order());
}

// ---- internal order ----

std::vector<std::uint32_t> Simulation::Impl::spatial_order() const {
  const std::size_t n = particles_.size();
  const auto& x = particles_.position_m;
  // Cells one cutoff wide over the moving particles' extent (the box on periodic axes).
  double r_max = 0.0;
  for (const double r : particles_.radius_m) r_max = std::max(r_max, r);
  const double cell_m = 2.0 * r_max + config_.skin_m;
  double lo[3], len[3];
  std::uint64_t cells[3];
  for (int a = 0; a < 3; ++a) {
    const auto s = static_cast<std::size_t>(a);
    if (box_.periodic[s]) {
      lo[s] = bed::coordinate(box_.lo, a);
      len[s] = box_.length(a);
    } else {
      double mn = kInf, mx = -kInf;
      for (const std::uint32_t p : mobile_) {
        mn = std::min(mn, bed::coordinate(x[p], a));
        mx = std::max(mx, bed::coordinate(x[p], a));
      }
      lo[s] = mn;
      len[s] = mx - mn;
    }
    // At most 2^20 cells per axis: the key fits 64 bits.
    cells[s] = static_cast<std::uint64_t>(std::clamp(std::floor(len[s] / cell_m), 1.0, 1048576.0));
  }
  // The longest extent varies slowest, so that a thread's contiguous share is a slab across it.
  int axis[3] = {0, 1, 2};
  std::sort(axis, axis + 3, [&](int a, int b) { return len[a] != len[b] ? len[a] > len[b] : a > b; });
  const auto cell_of = [&](const Vec3& p, int a) -> std::uint64_t {
    const auto s = static_cast<std::size_t>(a);
    if (!(len[s] > 0.0)) return 0;
    const double c = std::floor((bed::coordinate(p, a) - lo[s]) / len[s] * static_cast<double>(cells[s]));
    return static_cast<std::uint64_t>(std::clamp(c, 0.0, static_cast<double>(cells[s] - 1)));
  };
  struct Keyed {
    std::uint64_t key;
    std::uint32_t particle;  // given index: ties, and the result
  };
  std::vector<Keyed> moving;
  moving.reserve(mobile_.size());
  for (const std::uint32_t p : mobile_) {
    const std::uint64_t key =
        (cell_of(x[p], axis[0]) * cells[axis[1]] + cell_of(x[p], axis[1])) * cells[axis[2]] + cell_of(x[p], axis[2]);
    moving.push_back({key, order_[p]});
  }
  std::sort(moving.begin(), moving.end(),
            [](const Keyed& a, const Keyed& b) { return a.key != b.key ? a.key < b.key : a.particle < b.particle; });
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::uint32_t u = 0; u < n; ++u)
    if (particles_.frozen(rank_[u])) order.push_back(u);  // frozen first, in the given order
  for (const Keyed& k : moving) order.push_back(k.particle);
  return order;
}

void Simulation::Impl::apply_order(const std::vector<std::uint32_t>& order) {
  const std::size_t n = particles_.size();
  // from[a]: the current slot of what goes to slot a; to: its inverse (the neighbour list's renaming).
  std::vector<std::uint32_t> from(n), to(n);
  for (std::size_t a = 0; a < n; ++a) {
    from[a] = rank_[order[a]];
    to[from[a]] = static_cast<std::uint32_t>(a);
  }
  Particles& p = particles_;
  gather_into(p.position_m, from);
  gather_into(p.velocity_m_s, from);
  gather_into(p.angular_velocity_rad_s, from);
  gather_into(half_step_velocity_, from);  // a sort comes after this step's drift
  gather_into(half_step_angular_velocity_, from);
  gather_into(p.force_n, from);
  gather_into(p.torque_n_m, from);
  gather_into(p.radius_m, from);
  gather_into(p.mass_kg, from);
  gather_into(p.inertia_kg_m2, from);
  gather_into(p.material, from);
  gather_into(p.group, from);
  gather_into(contact_mass_, from);
  gather_into(inv_mass_, from);
  gather_into(inv_inertia_, from);
  gather_slots(wall_history_, from, walls_.size());
  gather_slots(wall_force_on_particle_, from, walls_.size());
  gather_slots(wall_touching_, from, walls_.size());
  neighbors_.relabel(to);
  order_ = order;
  permuted_ = false;
  for (std::size_t a = 0; a < n; ++a) {
    rank_[order_[a]] = static_cast<std::uint32_t>(a);
    permuted_ = permuted_ || order_[a] != a;
  }
  mobile_.clear();
  for (std::size_t a = 0; a < n; ++a)
    if (!p.frozen(a)) mobile_.push_back(static_cast<std::uint32_t>(a));
  resize_pair_arrays();
  user_stale_ = true;
  user_neighbors_stale_ = true;
}

const Particles& Simulation::Impl::particles() const noexcept {
  if (!permuted_) return particles_;
  if (user_stale_) {
    for (std::size_t a = 0; a < order_.size(); ++a) {
      const std::uint32_t u = order_[a];
      user_.position_m[u] = particles_.position_m[a];
      user_.velocity_m_s[u] = particles_.velocity_m_s[a];
      user_.angular_velocity_rad_s[u] = particles_.angular_velocity_rad_s[a];
      user_.force_n[u] = particles_.force_n[a];
      user_.torque_n_m[u] = particles_.torque_n_m[a];
    }
    user_stale_ = false;
  }
  return user_;
}

std::span<Vec3> Simulation::Impl::velocities_m_s() noexcept {
  user_velocities_written_ = true;
  if (!permuted_) return particles_.velocity_m_s;
  particles();
  return user_.velocity_m_s;
}

std::span<Vec3> Simulation::Impl::angular_velocities_rad_s() noexcept {
  user_velocities_written_ = true;
  if (!permuted_) return particles_.angular_velocity_rad_s;
  particles();
  return user_.angular_velocity_rad_s;
}

Simulation::UnorderedKinematics Simulation::Impl::unordered_kinematics() noexcept {
  internal_velocities_written_ = true;
  user_stale_ = true;  // particles()'s copy no longer has these velocities
  return {particles_.velocity_m_s, particles_.angular_velocity_rad_s, particles_.force_n, particles_.torque_n_m};
}

void Simulation::Impl::take_user_velocities() {
  if (!user_velocities_written_ && !internal_velocities_written_) return;
  if (permuted_ && user_velocities_written_) {
    for (std::size_t a = 0; a < order_.size(); ++a) {
      particles_.velocity_m_s[a] = user_.velocity_m_s[order_[a]];
      particles_.angular_velocity_rad_s[a] = user_.angular_velocity_rad_s[order_[a]];
    }
  }
  user_velocities_written_ = false;
  internal_velocities_written_ = false;
  // The drift rewrites the moving particles' half-step values; a frozen one's is its velocity.
  // (FIRE writes velocities every step: no pass at all without frozen particles.)
  if (mobile_.size() == particles_.size()) return;
  for (std::size_t a = 0; a < particles_.size(); ++a) {
    if (!particles_.frozen(a)) continue;
    half_step_velocity_[a] = particles_.velocity_m_s[a];
    half_step_angular_velocity_[a] = particles_.angular_velocity_rad_s[a];
  }
}

const NeighborList& Simulation::Impl::neighbor_list() const {
  if (!permuted_) return neighbors_;
  if (user_neighbors_stale_) {
    user_neighbors_ = neighbors_;
    user_neighbors_.relabel(order_);
    user_neighbors_stale_ = false;
  }
  return user_neighbors_;
}

void Simulation::Impl::TeamBarrier::wait(int team) noexcept {
  const std::uint32_t generation = generation_.load(std::memory_order_acquire);
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
    arrived_.store(0, std::memory_order_relaxed);
    generation_.store(generation + 1, std::memory_order_release);
    generation_.notify_all();
    return;
  }
  // A few microseconds of spinning (a phase ends within that on a quiet machine), then sleep.
  for (int spin = 0; spin < 4000; ++spin) {
    if (generation_.load(std::memory_order_acquire) != generation) return;
#if defined(__x86_64__)
    __builtin_ia32_pause();
#endif
  }
  while (generation_.load(std::memory_order_acquire) == generation) generation_.wait(generation, std::memory_order_acquire);
}

void Simulation::Impl::team_barrier() noexcept {
  // The team OpenMP gave, not the one asked for (it may give fewer threads).
  if (const int team = omp_get_num_threads(); team > 1) barrier_.wait(team);
}

int Simulation::Impl::threads() const noexcept { return config_.threads > 0 ? config_.threads : omp_get_max_threads(); }

void Simulation::Impl::reset_thread_slots(int team) {
  if (slots_.size() < static_cast<std::size_t>(team)) slots_.resize(static_cast<std::size_t>(team));
  for (ThreadSlot& s : slots_) s = ThreadSlot{DisplacementBound{}, std::numeric_limits<std::size_t>::max()};
}

std::size_t Simulation::Impl::first_non_finite() const noexcept {
  std::size_t bad = std::numeric_limits<std::size_t>::max();
  for (const ThreadSlot& s : slots_) bad = std::min(bad, s.first_non_finite);
  return bad;
}

void Simulation::Impl::resize_pair_arrays() {
  split_team_ = 0;  // new pairs or new particle slots
  // resize keeps capacity: after the first few builds no allocation happens here.
  const std::size_t n_pairs = neighbors_.pair_count();
  pair_force_.resize(n_pairs);
  pair_touching_.resize(n_pairs);
  pair_effective_radius_.resize(n_pairs);
  pair_effective_mass_.resize(n_pairs);
  // A carried-over history is non-zero only for a pair that touched: flag those so that the next
  // evaluation clears the history if they no longer touch. New pairs start at zero.
  const Vec3* hist = neighbors_.history().data();
  const std::uint32_t* pi = neighbors_.first().data();
  const std::uint32_t* pj = neighbors_.neighbors().data();
  const double* r = particles_.radius_m.data();
  for (std::size_t k = 0; k < n_pairs; ++k) {
    pair_touching_[k] = hist[k] == Vec3{} ? 0 : 1;
    pair_effective_radius_[k] = contact::effective_radius(r[pi[k]], r[pj[k]]);
    pair_effective_mass_[k] = contact::effective_mass(contact_mass_[pi[k]], contact_mass_[pj[k]]);
  }
}

void Simulation::Impl::prepare_split(int team) {
  const std::size_t n = particles_.size();
  const std::size_t n_pairs = neighbors_.pair_count();
  const auto t_count = static_cast<std::size_t>(std::max(team, 1));
  const std::uint32_t* head = neighbors_.head().data();
  const std::uint32_t* pj = neighbors_.neighbors().data();
  // Thread t owns the rows (particles) [row_cut_[t], row_cut_[t + 1]) and their pairs; a pair
  // whose j another thread owns is evaluated by both (the owner of j keeps its own copy of the
  // spring). The cuts balance an estimate of each thread's work in a step, from the contacts of
  // the last evaluation (relative costs, rounded from per-phase clocks of the settling benchmark:
  // a pair's distance test 4, its contact law 18 more, a moving particle's drift, walls and kick
  // 18, a wall contact 30 more; an incoming pair twice a pair's test, its lines being another
  // core's).
  // The split changes no result (pair_forces), only who does what.
  constexpr std::uint64_t kTest = 4, kLaw = 18, kParticle = 18, kWallContact = 30, kIncomingTest = 8;
  const std::uint8_t* touching = pair_touching_.data();
  const std::size_t n_walls = walls_.size();
  std::vector<std::uint64_t> work_before(n + 1, 0);  // the rows' work up to row p
  for (std::size_t p = 0; p < n; ++p) {
    std::uint64_t row = 0;
    for (std::uint32_t k = head[p]; k < head[p + 1]; ++k) row += kTest + (touching[k] ? kLaw : 0);
    if (!particles_.frozen(p)) {
      row += kParticle;
      for (std::size_t wi = 0; wi < n_walls; ++wi) row += wall_touching_[p * n_walls + wi] ? kWallContact : 0;
    }
    work_before[p + 1] = work_before[p] + row;
  }
  const auto cut_rows = [&](const auto& target) {
    row_cut_.assign(t_count + 1, static_cast<std::uint32_t>(n));
    pair_cut_.assign(t_count + 1, n_pairs);
    row_cut_[0] = 0;
    pair_cut_[0] = 0;
    for (std::size_t t = 1; t < t_count; ++t) {
      const std::size_t row = static_cast<std::size_t>(
          std::lower_bound(work_before.begin(), work_before.end(), target(t)) - work_before.begin());
      row_cut_[t] = static_cast<std::uint32_t>(std::clamp<std::size_t>(row, row_cut_[t - 1], n));
      pair_cut_[t] = head[row_cut_[t]];
    }
  };
  const auto owner_of = [&](std::uint32_t p) {
    std::size_t t = 0;
    while (p >= row_cut_[t + 1]) ++t;
    return t;
  };
  std::vector<std::size_t> incoming_count(t_count + 1, 0);
  std::vector<std::uint64_t> incoming_work(t_count + 1, 0);
  const auto count_incoming = [&] {
    std::fill(incoming_count.begin(), incoming_count.end(), 0);
    std::fill(incoming_work.begin(), incoming_work.end(), 0);
    for (std::size_t t = 0; t < t_count; ++t) {
      for (std::size_t k = pair_cut_[t]; k < pair_cut_[t + 1]; ++k) {
        if (pj[k] < row_cut_[t + 1]) continue;
        const std::size_t o = owner_of(pj[k]);
        ++incoming_count[o];
        incoming_work[o] += kIncomingTest + (touching[k] ? kLaw : 0);
      }
    }
  };
  // Each thread's share of the rows' work first; then again with each thread's incoming pairs
  // as its work.
  rebalance(t_count);
  std::vector<double> share_before(t_count + 1, 0.0);
  for (std::size_t t = 0; t < t_count; ++t) share_before[t + 1] = share_before[t] + work_share_[t];
  const auto portion = [&](std::uint64_t work, std::size_t t) {
    return static_cast<std::uint64_t>(std::llround(static_cast<double>(work) * share_before[t]));
  };
  const std::uint64_t rows_work = work_before[n];
  cut_rows([&](std::size_t t) { return portion(rows_work, t); });
  if (t_count > 1) {
    count_incoming();
    std::uint64_t total = rows_work;
    for (std::size_t t = 0; t < t_count; ++t) total += incoming_work[t];
    cut_rows([&](std::size_t t) {
      std::uint64_t before = 0;
      for (std::size_t u = 0; u < t; ++u) before += incoming_work[u];
      const std::uint64_t want = portion(total, t);
      return want > before ? want - before : 0;
    });
  }
  mobile_cut_.assign(t_count + 1, mobile_.size());
  mobile_cut_[0] = 0;
  for (std::size_t t = 1; t < t_count; ++t)
    mobile_cut_[t] = static_cast<std::size_t>(std::lower_bound(mobile_.begin(), mobile_.end(), row_cut_[t]) - mobile_.begin());
  // Each thread's doubled pairs, in increasing k, with its copies of their springs.
  count_incoming();
  incoming_cut_.assign(t_count + 1, 0);
  for (std::size_t t = 0; t < t_count; ++t) incoming_cut_[t + 1] = incoming_cut_[t] + incoming_count[t];
  incoming_.resize(incoming_cut_[t_count]);
  incoming_history_.resize(incoming_.size());
  incoming_touching_.resize(incoming_.size());
  std::vector<std::size_t> fill(incoming_cut_.begin(), incoming_cut_.end() - 1);
  const Vec3* hist = neighbors_.history().data();
  for (std::size_t t = 0; t < t_count; ++t) {
    for (std::size_t k = pair_cut_[t]; k < pair_cut_[t + 1]; ++k) {
      if (pj[k] < row_cut_[t + 1]) continue;
      const std::size_t c = fill[owner_of(pj[k])]++;
      incoming_[c] = static_cast<std::uint32_t>(k);
      incoming_history_[c] = hist[k];
      incoming_touching_[c] = pair_touching_[k];
    }
  }
  // The sums start from gravity (after a sort they hold other slots' values).
  const Vec3 g = config_.gravity_m_s2;
  for (std::size_t p = 0; p < n; ++p) {
    accumulated_force_[p] = particles_.mass_kg[p] * g;
    accumulated_torque_[p] = Vec3{};
  }
  split_team_ = team;
}

void Simulation::Impl::rebalance(std::size_t team) {
  if (work_share_.size() != team) {
    work_share_.assign(team, 1.0 / static_cast<double>(team));
    busy_.assign(team, BusyClock{});
    return;
  }
  if (team < 2) return;
  // A few milliseconds of work at least (a rebuild can follow a rebuild), or keep counting.
  std::int64_t total_ns = 0;
  for (const BusyClock& b : busy_) total_ns += b.ns;
  if (total_ns < 2'000'000) return;
  for (const BusyClock& b : busy_)
    if (b.ns <= 0) return;
  // Thread t did work_share_[t] of the estimate in busy_[t]: its speed. Shares in proportion to
  // the speeds would balance the last window exactly; a quarter of the way there in logarithm
  // (a geometric step) keeps one noisy window (the host descheduling a core) from throwing the
  // cut far, and a steady imbalance still vanishes within some ten rebuilds.
  constexpr double kStep = 0.25;
  const double mean_ns = static_cast<double>(total_ns) / static_cast<double>(team);
  double sum = 0.0;
  for (std::size_t t = 0; t < team; ++t) {
    work_share_[t] *= std::pow(mean_ns / static_cast<double>(busy_[t].ns), kStep);
    sum += work_share_[t];
  }
  // No share below a quarter of an equal one or above twice it: a core stalled for a whole window
  // (a suspended VM) must not leave the other with everything.
  const double equal = 1.0 / static_cast<double>(team);
  double clamped = 0.0;
  for (double& f : work_share_) {
    f = std::clamp(f / sum, 0.25 * equal, 2.0 * equal);
    clamped += f;
  }
  for (double& f : work_share_) f /= clamped;
  for (BusyClock& b : busy_) b.ns = 0;
}

std::pair<std::size_t, std::size_t> Simulation::Impl::mobile_share() const noexcept {
  const auto team = static_cast<std::size_t>(omp_get_num_threads());
  const auto me = static_cast<std::size_t>(omp_get_thread_num());
  // The first drift of a run on a new team comes before its split.
  if (static_cast<std::size_t>(split_team_) != team) {
    const std::size_t n = mobile_.size();
    return {n * me / team, n * (me + 1) / team};
  }
  return {mobile_cut_[me], mobile_cut_[me + 1]};
}

void Simulation::Impl::drift() {
  const std::uint32_t* movers = mobile_.data();
  Vec3* x = particles_.position_m.data();
  const Vec3* v = particles_.velocity_m_s.data();
  const Vec3* w = particles_.angular_velocity_rad_s.data();
  const Vec3* force = particles_.force_n.data();
  const Vec3* torque = particles_.torque_n_m.data();
  const double* inv_m = inv_mass_.data();
  const double* inv_i = inv_inertia_.data();
  const Vec3* reference = neighbors_.reference_positions().data();
  const double* allowance2 = neighbors_.allowances2().data();
  const bool px = box_.periodic[0], py = box_.periodic[1], pz = box_.periodic[2];
  const Vec3 lo = box_.lo;
  const Vec3 len = box_.length();
  const double dt = config_.dt_s;
  const double half_dt = 0.5 * dt;
  const MinimumImage image = image_;
  DisplacementBound moved;
  const auto [s_begin, s_end] = mobile_share();
  // The half kick goes to arrays of its own, which the pair loops and the walls read: so an owner
  // can kick its particles (finish_particles) while another thread's pair loop still reads them.
  Vec3* v_half = half_step_velocity_.data();
  Vec3* w_half = half_step_angular_velocity_.data();
  for (std::size_t s = s_begin; s < s_end; ++s) {
    const std::uint32_t p = movers[s];
    v_half[p] = v[p] + (half_dt * inv_m[p]) * force[p];
    w_half[p] = w[p] + (half_dt * inv_i[p]) * torque[p];
    Vec3& xp = x[p];
    xp += dt * v_half[p];
    if (px) bed::wrap_coordinate(xp.x, lo.x, len.x);
    if (py) bed::wrap_coordinate(xp.y, lo.y, len.y);
    if (pz) bed::wrap_coordinate(xp.z, lo.z, len.z);
    moved.add(image(xp - reference[p]), allowance2[p]);
  }
  slots_[static_cast<std::size_t>(omp_get_thread_num())].displacement = moved;
  team_barrier();
}

bool Simulation::Impl::sort_due() const noexcept { return sorting_ && step_ % config_.spatial_sort_period_steps == 0; }

bool Simulation::Impl::rebuild_due() const noexcept {
  DisplacementBound moved;
  for (const ThreadSlot& s : slots_) moved.merge(s.displacement);
  if (mobile_.size() < particles_.size()) moved.add_at_rest();  // the frozen particles stay put
  return neighbors_.must_rebuild(moved);  // neighbor_list.hpp
}

void Simulation::Impl::refresh_neighbours() {
  // The spatial sort on its schedule (a function of the step count, so a resumed run sorts where
  // an uninterrupted one does).
  if (sort_due()) apply_order(spatial_order());
  if (rebuild_due()) {
    neighbors_.build(box_, particles_.position_m, particles_.radius_m, particles_.group, particles_.groups);
    resize_pair_arrays();
  }
}

namespace {

// Touching pairs are gathered into batches, structure of arrays, and the contact law runs over a
// batch as one loop that the compiler vectorises (`omp simd`; several square roots and divisions
// per contact make the law throughput-bound, and vector units take 2-8 of them at once). The law
// is the same inline code (contact::sphere_sphere_geometry, update_tangential_history,
// hertz_mindlin_force / linear_force) as everywhere else, applied lane by lane; IEEE arithmetic
// without contraction gives every lane the bits the scalar code gives.
constexpr std::size_t kBatch = 64;

struct ContactBatch {
  std::uint32_t pair[kBatch];
  double dx[kBatch], dy[kBatch], dz[kBatch];     // x_j - x_i (minimum image)
  double vx[kBatch], vy[kBatch], vz[kBatch];     // v_i - v_j
  double wix[kBatch], wiy[kBatch], wiz[kBatch];  // w_i
  double wjx[kBatch], wjy[kBatch], wjz[kBatch];  // w_j
  double ri[kBatch], rj[kBatch], r_star[kBatch], m_star[kBatch];
  double hx[kBatch], hy[kBatch], hz[kBatch];     // history in, updated history out
  double fx[kBatch], fy[kBatch], fz[kBatch];     // force on i
  double tix[kBatch], tiy[kBatch], tiz[kBatch];  // torque on i
  double tjx[kBatch], tjy[kBatch], tjz[kBatch];  // torque on j
};

// One law per batch (a system of one material, the usual case, never splits a batch), and the
// tangential scheme, the Coulomb limit, limit_force and rolling fixed at compile time: the loop
// body is then straight-line code. An always-inline body: simd::Variants makes one function of it per
// instruction set (AVX-512 with 512-bit vectors, AVX2, the baseline), each flattened so that the
// whole law is inlined into the loop; none uses FMA (this file is built with -ffp-contract=off,
// and neither target enables it), so all give the scalar law's bits.
template <class Law, contact::TangentialScheme kScheme, contact::CoulombLimit kLimit, bool kLimitForce,
          contact::RollingResistance kRolling>
[[gnu::always_inline]] inline void contact_batch_body(ContactBatch& b, std::size_t count, const typename Law::Pair& law,
                                                      double dt_s) noexcept {
#pragma GCC ivdep
  for (std::size_t c = 0; c < count; ++c) {
    Vec3 xi{b.hx[c], b.hy[c], b.hz[c]};
    contact::ContactForces f = contact::pair_contact<Law, kScheme, kLimit, kLimitForce, kRolling>(
        law, contact::switches(law), {b.dx[c], b.dy[c], b.dz[c]}, {b.vx[c], b.vy[c], b.vz[c]},
        {b.wix[c], b.wiy[c], b.wiz[c]}, {b.wjx[c], b.wjy[c], b.wjz[c]}, b.ri[c], b.rj[c], dt_s, b.r_star[c], b.m_star[c],
        xi);
    b.hx[c] = xi.x;
    b.hy[c] = xi.y;
    b.hz[c] = xi.z;
    b.fx[c] = f.force_on_i_n.x;
    b.fy[c] = f.force_on_i_n.y;
    b.fz[c] = f.force_on_i_n.z;
    b.tix[c] = f.torque_on_i_n_m.x;
    b.tiy[c] = f.torque_on_i_n_m.y;
    b.tiz[c] = f.torque_on_i_n_m.z;
    b.tjx[c] = f.torque_on_j_n_m.x;
    b.tjy[c] = f.torque_on_j_n_m.y;
    b.tjz[c] = f.torque_on_j_n_m.z;
  }
}

// The batch kernels of one law for one instruction set and tangential scheme, by limit_force,
// Coulomb limit and rolling resistance (each pair of materials has its own): picked once per force
// evaluation.
template <class Law>
struct BatchKernels {
  using Kernel = void (*)(ContactBatch&, std::size_t, const typename Law::Pair&, double) noexcept;
  Kernel kernel[2][2][2];  // [limit_force][total_force][rolling on]
  template <contact::TangentialScheme kScheme, bool kLimitForce, contact::CoulombLimit kLimit, contact::RollingResistance kRolling>
  static Kernel one(simd::Isa isa) noexcept {
    return simd::Variants<&contact_batch_body<Law, kScheme, kLimit, kLimitForce, kRolling>>::pick(isa);
  }
  template <contact::TangentialScheme kScheme, bool kLimitForce>
  static void fill(Kernel (&k)[2][2], simd::Isa isa) noexcept {
    using L = contact::CoulombLimit;
    using R = contact::RollingResistance;
    k[0][0] = one<kScheme, kLimitForce, L::spring_only, R::off>(isa);
    k[0][1] = one<kScheme, kLimitForce, L::spring_only, R::on>(isa);
    k[1][0] = one<kScheme, kLimitForce, L::total_force, R::off>(isa);
    k[1][1] = one<kScheme, kLimitForce, L::total_force, R::on>(isa);
  }
  template <contact::TangentialScheme kScheme>
  static BatchKernels of(simd::Isa isa) noexcept {
    BatchKernels b{};
    fill<kScheme, false>(b.kernel[0], isa);
    fill<kScheme, true>(b.kernel[1], isa);
    return b;
  }
  static BatchKernels of(simd::Isa isa, contact::TangentialScheme scheme) noexcept {
    return scheme == contact::TangentialScheme::synchronized ? of<contact::TangentialScheme::synchronized>(isa)
                                                             : of<contact::TangentialScheme::standard>(isa);
  }
  Kernel operator()(const typename Law::Pair& law) const noexcept {
    return kernel[law.limit_force][law.coulomb_limit == contact::CoulombLimit::total_force]
                 [contact::rolling_of(contact::switches(law)) == contact::RollingResistance::on];
  }
};

}  // namespace

template <class Law>
void Simulation::Impl::pair_forces(const std::vector<typename Law::Pair>& table, double history_dt_s, bool kick) {
  const std::uint32_t* pi = neighbors_.first().data();
  const std::uint32_t* pj = neighbors_.neighbors().data();
  Vec3* hist = neighbors_.history().data();
  const Vec3* x = particles_.position_m.data();
  const double* r = particles_.radius_m.data();
  const std::uint32_t* mat = particles_.material.data();
  Vec3* fk = pair_force_.data();
  std::uint8_t* touching = pair_touching_.data();
  const double* r_star = pair_effective_radius_.data();
  const double* m_star = pair_effective_mass_.data();
  const typename Law::Pair* laws = table.data();
  const std::size_t nm = material_count_;
  const MinimumImage image = image_;
  const contact::TangentialScheme scheme = config_.scheme;
  const BatchKernels<Law> kernels = BatchKernels<Law>::of(isa_, scheme);

  // This thread's rows (prepare_split ran for this team: step() and team_phases see to it).
  const auto me = static_cast<std::size_t>(omp_get_thread_num());
  const std::uint32_t own_end = row_cut_[me + 1];
  const Vec3* v = half_step_velocity_.data();
  const Vec3* w = half_step_angular_velocity_.data();
  // Each particle's contact forces are summed by the thread that owns it, in pair order, so
  // that every team size gives the bits one thread gives: first the pairs of earlier threads'
  // rows that end on its particles (incoming_, evaluated again here, as LAMMPS does across
  // processors with `newton off`), then its own rows. So no thread waits for another's sums.
  Vec3* acc_f = accumulated_force_.data();
  Vec3* acc_t = accumulated_torque_.data();
  Vec3* in_hist = incoming_history_.data();
  std::uint8_t* in_touching = incoming_touching_.data();
  bool incoming = false;  // what the batch holds: slots of incoming_, or pair indices
  const auto deposit = [&](std::uint32_t slot, const Vec3& xi, const Vec3& f, const Vec3& t_i, const Vec3& t_j) {
    if (incoming) {
      in_hist[slot] = xi;
      const std::uint32_t j = pj[incoming_[slot]];
      acc_f[j] -= f;
      acc_t[j] += t_j;
      return;
    }
    hist[slot] = xi;
    fk[slot] = f;  // what love_weber_stress reads
    if (const std::uint32_t j = pj[slot]; j < own_end) {
      acc_f[j] -= f;
      acc_t[j] += t_j;
    }
    acc_f[pi[slot]] += f;
    acc_t[pi[slot]] += t_i;
  };
  ContactBatch batch;
  std::size_t count = 0;
  std::size_t batch_law = 0;
  const auto flush = [&] {
    const typename Law::Pair& law = laws[batch_law];
    kernels(law)(batch, count, law, history_dt_s);
    for (std::size_t c = 0; c < count; ++c)
      deposit(batch.pair[c], {batch.hx[c], batch.hy[c], batch.hz[c]}, {batch.fx[c], batch.fy[c], batch.fz[c]},
              {batch.tix[c], batch.tiy[c], batch.tiz[c]}, {batch.tjx[c], batch.tjy[c], batch.tjz[c]});
    count = 0;
  };
  // Pair k (slot: where its spring lives) into the batch if it touches; no force, no history if
  // not (LIGGGHTS surfacesClose).
  const auto visit = [&](std::size_t k, std::uint32_t slot, Vec3* spring, std::uint8_t& touches) {
    const std::uint32_t i = pi[k];
    const std::uint32_t j = pj[k];
    const Vec3 d = image(x[j] - x[i]);
    const double r_sum = r[i] + r[j];
    if (norm2(d) >= r_sum * r_sum) {
      if (touches) {
        *spring = Vec3{};
        touches = 0;
      }
      return;
    }
    touches = 1;
    const std::size_t law = mat[i] * nm + mat[j];
    if (law != batch_law) {
      if (count > 0) flush();
      batch_law = law;
    }
    const Vec3 v_lin = v[i] - v[j];
    batch.pair[count] = slot;
    batch.dx[count] = d.x;
    batch.dy[count] = d.y;
    batch.dz[count] = d.z;
    batch.vx[count] = v_lin.x;
    batch.vy[count] = v_lin.y;
    batch.vz[count] = v_lin.z;
    batch.wix[count] = w[i].x;
    batch.wiy[count] = w[i].y;
    batch.wiz[count] = w[i].z;
    batch.wjx[count] = w[j].x;
    batch.wjy[count] = w[j].y;
    batch.wjz[count] = w[j].z;
    batch.ri[count] = r[i];
    batch.rj[count] = r[j];
    batch.r_star[count] = r_star[k];
    batch.m_star[count] = m_star[k];
    batch.hx[count] = spring->x;
    batch.hy[count] = spring->y;
    batch.hz[count] = spring->z;
    if (++count == kBatch) flush();
  };
  incoming = true;
  for (std::size_t c = incoming_cut_[me]; c < incoming_cut_[me + 1]; ++c)
    visit(incoming_[c], static_cast<std::uint32_t>(c), in_hist + c, in_touching[c]);
  if (count > 0) flush();
  incoming = false;
  for (std::size_t k = pair_cut_[me]; k < pair_cut_[me + 1]; ++k)
    visit(k, static_cast<std::uint32_t>(k), hist + k, touching[k]);
  if (count > 0) flush();
  finish_particles<Law>(table, history_dt_s, kick);
}

template <class Law>
void Simulation::Impl::finish_particles(const std::vector<typename Law::Pair>& table, double history_dt_s, bool kick) {
  Vec3* x = particles_.position_m.data();
  Vec3* v = particles_.velocity_m_s.data();
  Vec3* w = particles_.angular_velocity_rad_s.data();
  const Vec3* v_half = half_step_velocity_.data();
  const Vec3* w_half = half_step_angular_velocity_.data();
  Vec3* force = particles_.force_n.data();
  Vec3* torque = particles_.torque_n_m.data();
  const double* r = particles_.radius_m.data();
  const double* mass = particles_.mass_kg.data();
  const double* inv_m = inv_mass_.data();
  const double* inv_i = inv_inertia_.data();
  const std::uint32_t* mat = particles_.material.data();
  const std::size_t n_walls = walls_.size();
  const contact::PlaneWall* planes = planes_.data();
  const Wall* walls = walls_.data();
  Vec3* wall_hist = wall_history_.data();
  Vec3* wall_f = wall_force_on_particle_.data();
  std::uint8_t* wall_touching = wall_touching_.data();
  const typename Law::Pair* laws = table.data();
  const std::size_t nm = material_count_;
  const Vec3 g = config_.gravity_m_s2;
  const double half_dt = 0.5 * config_.dt_s;
  const contact::TangentialScheme scheme = config_.scheme;
  std::size_t first_bad = std::numeric_limits<std::size_t>::max();

  Vec3* acc_f = accumulated_force_.data();
  Vec3* acc_t = accumulated_torque_.data();
  const auto [s_begin, s_end] = mobile_share();
  for (const std::uint32_t p : std::span(mobile_).subspan(s_begin, s_end - s_begin)) {
    Vec3 f = acc_f[p];
    Vec3 t = acc_t[p];
    acc_f[p] = mass[p] * g;  // the next evaluation's start
    acc_t[p] = Vec3{};
    for (std::size_t wi = 0; wi < n_walls; ++wi) {
      const std::size_t slot = p * n_walls + wi;
      // The distance test of sphere_wall_geometry, alone: most particles touch no wall.
      if (dot(x[p] - planes[wi].point_m, planes[wi].normal) >= r[p]) {
        if (wall_touching[slot]) {
          wall_hist[slot] = Vec3{};
          wall_f[slot] = Vec3{};
          wall_touching[slot] = 0;
        }
        continue;
      }
      const contact::ContactForces c = contact::wall_contact<Law>(
          laws[mat[p] * nm + walls[wi].material], {x[p], v_half[p], w_half[p], r[p], mass[p]}, planes[wi], scheme,
          history_dt_s, wall_hist[slot]);
      wall_f[slot] = c.force_on_i_n;
      wall_touching[slot] = 1;
      f += c.force_on_i_n;
      t += c.torque_on_i_n_m;
    }
    force[p] = f;
    torque[p] = t;
    if (kick) {
      v[p] = v_half[p] + (half_dt * inv_m[p]) * f;
      w[p] = w_half[p] + (half_dt * inv_i[p]) * t;
    }
    // A sum is finite only if every term is (an inf or NaN anywhere propagates), so one test
    // covers the nine components.
    const double all = v[p].x + v[p].y + v[p].z + w[p].x + w[p].y + w[p].z + x[p].x + x[p].y + x[p].z;
    if (!std::isfinite(all)) first_bad = std::min(first_bad, static_cast<std::size_t>(p));
  }
  ThreadSlot& slot = slots_[static_cast<std::size_t>(omp_get_thread_num())];
  slot.first_non_finite = std::min(slot.first_non_finite, first_bad);
}

void Simulation::Impl::forces(double history_dt_s, bool kick) {
  // The law's table, visited once: inside, every loop is the law's own instantiation.
  std::visit(
      [&](const auto& table) {
        pair_forces<typename std::decay_t<decltype(table)>::law>(table.pairs, history_dt_s, kick);
      },
      pair_table_);
}

int Simulation::Impl::step_team() const noexcept {
  // Small systems run on one thread: waking a team costs microseconds (far more on a loaded
  // machine), which a few hundred particles do not repay. Results do not depend on it.
  return mobile_.size() >= kMinParallelParticles ? threads() : 1;
}

void Simulation::Impl::begin_step(int team) {
  reset_thread_slots(team);
  take_user_velocities();
  user_stale_ = true;
  user_neighbors_stale_ = true;
  ++step_;
  // The walls move before the drift (which does not read them): one thread, no barrier.
  for (Wall& wall : walls_) wall.position_m += config_.dt_s * wall.velocity_m_s;
  for (std::size_t wi = 0; wi < walls_.size(); ++wi) planes_[wi] = plane_of(walls_[wi]);
}

void Simulation::Impl::team_phases(std::exception_ptr& failure) {
  const int team = omp_get_num_threads();
  // Read before the drift's barrier: the single below, after it, is the only writer.
  const bool split_stale = split_team_ != team;
  const auto clock = [] { return std::chrono::steady_clock::now(); };
  const auto drift_begin = clock();
  drift();
  const auto drift_end = clock();
  // Every thread reads the same slots after the drift's barrier, so all take the same branch;
  // most steps need neither a sort nor a rebuild, and skip the single's barrier. That barrier is
  // OpenMP's (a system call, but rare): at it the other threads run the tasks a rebuild creates
  // (NeighborList's size classes).
  if (split_stale || sort_due() || rebuild_due()) {
#pragma omp single
    {
      try {
        refresh_neighbours();
        if (split_team_ != team) prepare_split(team);
      } catch (...) {
        failure = std::current_exception();
      }
    }
  }
  if (failure) return;
  const auto forces_begin = clock();
  forces(config_.dt_s, true);
  // Read by the next split's rebalance, after the barriers that follow (busy_ is sized for this
  // team: its split ran before the forces).
  busy_[static_cast<std::size_t>(omp_get_thread_num())].ns +=
      std::chrono::duration_cast<std::chrono::nanoseconds>((drift_end - drift_begin) + (clock() - forces_begin))
          .count();
}

void Simulation::Impl::end_step() {
  const std::size_t bad = first_non_finite();
  if (bad != std::numeric_limits<std::size_t>::max()) throw_non_finite(bad);
  if (has_servo_) update_servos();
  if (config_.blowup_window_steps > 0 && step_ % config_.blowup_window_steps == 0) check_energy();
}

void Simulation::Impl::step() {
  const int team = step_team();
  begin_step(team);
  if (team == 1) {
    // No parallel region: the phases are orphaned worksharing loops and run serially. A region
    // of one thread is not free: libgomp's barriers end in a futex wake, a system call, even for
    // a team of one, three per step: a cost comparable with a free-fall step of a small system.
    drift();
    refresh_neighbours();
    if (split_team_ != 1) prepare_split(1);
    forces(config_.dt_s, true);
  } else {
    std::exception_ptr failure;
#pragma omp parallel num_threads(team)
    team_phases(failure);
    if (failure) std::rethrow_exception(failure);
  }
  end_step();
}

void Simulation::Impl::run(std::size_t n_steps, const Simulation::Observer& observer, std::size_t every,
                           const Simulation& owner) {
  const int team = step_team();
  if (team == 1 || n_steps < 2) {
    for (std::size_t s = 1; s <= n_steps; ++s) {
      step();
      if (observer && every > 0 && s % every == 0) observer(owner);
    }
    return;
  }
  // A team: one parallel region for all the steps (a region's fork and join cost two system
  // calls per step in libgomp). Thread 0 runs what step() runs around the phases, and the
  // observer, between two barriers; so an observer runs inside the region (its own OpenMP loops
  // run on one thread). The same operations in the same order as step() after step().
  std::exception_ptr failure;
  begin_step(team);
#pragma omp parallel num_threads(team)
  {
    for (std::size_t s = 1; s <= n_steps; ++s) {
      team_phases(failure);
      team_barrier();  // the particle loop's end
      if (omp_get_thread_num() == 0 && !failure) {
        try {
          end_step();
          if (observer && every > 0 && s % every == 0) observer(owner);
          if (s < n_steps) begin_step(team);
        } catch (...) {
          failure = std::current_exception();
        }
      }
      team_barrier();
      if (failure) break;
    }
  }
  if (failure) std::rethrow_exception(failure);
}

void Simulation::Impl::update_servos() {
  for (std::size_t wi = 0; wi < walls_.size(); ++wi) {
    Wall& wall = walls_[wi];
    if (wall.motion != WallMotion::servo) continue;
    // Compressive force on the wall: the wall's forces on the particles, along its normal.
    const double f = dot(wall_force(wi), -wall_normal(wall));
    wall.velocity_m_s = servo_velocity(wall, f, wall_area(wall, box_));
  }
}

double Simulation::Impl::energy_floor_j() const noexcept {
  if (config_.blowup_energy_floor_j >= 0.0) return config_.blowup_energy_floor_j;
  double v_wall = 0.0;
  for (const Wall& w : walls_) {
    v_wall = std::max(v_wall, std::abs(w.velocity_m_s));
    if (w.motion == WallMotion::servo) v_wall = std::max(v_wall, w.servo.max_speed_m_s);
  }
  const double window_s = static_cast<double>(config_.blowup_window_steps) * config_.dt_s;
  const double speed = norm(config_.gravity_m_s2) * window_s + v_wall;
  double mass = 0.0;
  for (const std::uint32_t p : mobile_) mass += particles_.mass_kg[p];
  return 0.5 * mass * speed * speed;
}

void Simulation::Impl::check_energy() {
  const double ke = kinetic_energy().total();
  const double limit = config_.blowup_energy_factor * window_reference_j_;
  if (ke > limit) {
    std::size_t fastest = 0;  // internal slot
    double v2 = -1.0;
    for (const std::uint32_t p : mobile_) {
      const double s2 = norm2(particles_.velocity_m_s[p]);
      if (s2 > v2) {
        v2 = s2;
        fastest = p;
      }
    }
    std::ostringstream s;
    s.precision(6);
    s << "dem::Simulation blew up at step " << step_ << " (t = " << time_s() << " s): kinetic energy " << ke
      << " J exceeds " << config_.blowup_energy_factor << " x the reference " << window_reference_j_ << " J of "
      << config_.blowup_window_steps << " steps before; fastest particle " << order_[fastest] << " at |v| = " << std::sqrt(v2)
      << " m/s, position " << format_vec(particles_.position_m[fastest]) << ". The time step " << config_.dt_s
      << " s is probably too large (largest safe value "
      << largest_safe_time_step(time_report_, guard_fraction(config_)) << " s).";
    throw std::runtime_error(s.str());
  }
  window_reference_j_ = std::max({ke, elastic_energy(), energy_floor_j()});
}

void Simulation::Impl::throw_non_finite(std::size_t p) const {
  std::ostringstream s;
  s.precision(6);
  s << "dem::Simulation blew up at step " << step_ << " (t = " << time_s() << " s): particle " << order_[p]
    << " has a non-finite state: position " << format_vec(particles_.position_m[p]) << ", velocity "
    << format_vec(particles_.velocity_m_s[p]) << ", angular velocity " << format_vec(particles_.angular_velocity_rad_s[p])
    << ", force " << format_vec(particles_.force_n[p]) << ". The time step " << config_.dt_s
    << " s is probably too large (largest safe value "
    << largest_safe_time_step(time_report_, guard_fraction(config_)) << " s).";
  throw std::runtime_error(s.str());
}

void Simulation::Impl::set_servo_target_pressure(std::size_t wall, double pressure_pa) {
  if (wall >= walls_.size() || walls_[wall].motion != WallMotion::servo)
    refuse("set_servo_target_pressure: wall " + std::to_string(wall) + " is not a servo wall");
  if (!(pressure_pa >= 0.0) || !std::isfinite(pressure_pa))
    refuse("set_servo_target_pressure: the pressure must be finite and >= 0 Pa");
  walls_[wall].servo.target_pressure_pa = pressure_pa;
}

// ---- checkpoints ----

DynamicState Simulation::Impl::dynamic_state() const {
  DynamicState st;
  st.step = step_;
  const Particles& given = particles();
  st.force_n = given.force_n;
  st.torque_n_m = given.torque_n_m;
  const NeighborList& nl = neighbor_list();
  const auto pi = nl.first();
  const auto pj = nl.neighbors();
  const auto hist = nl.history();
  for (std::size_t k = 0; k < nl.pair_count(); ++k)
    if (!(hist[k] == Vec3{})) st.pair_histories.push_back({pi[k], pj[k], hist[k]});
  const std::size_t nw = walls_.size();
  for (std::size_t p = 0; p < rank_.size(); ++p)
    for (std::size_t w = 0; w < nw; ++w)
      if (const Vec3& h = wall_history_[rank_[p] * nw + w]; !(h == Vec3{}))
        st.wall_histories.push_back({static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(w), h});
  for (const Wall& w : walls_) {
    st.wall_position_m.push_back(w.position_m);
    st.wall_velocity_m_s.push_back(w.velocity_m_s);
  }
  if (permuted_) st.order = order_;
  return st;
}

void Simulation::Impl::restore(const DynamicState& st) {
  const std::size_t n = particles_.size();
  const std::size_t nw = walls_.size();
  if (st.force_n.size() != n || st.torque_n_m.size() != n)
    refuse("restore: the state has forces for " + std::to_string(st.force_n.size()) + " particles, the simulation " +
           std::to_string(n));
  if (st.wall_position_m.size() != nw || st.wall_velocity_m_s.size() != nw)
    refuse("restore: the state has " + std::to_string(st.wall_position_m.size()) + " walls, the simulation " +
           std::to_string(nw));
  // Everything below is in the given order; rank_ maps it to the current internal slots.
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(st.force_n[i]) || !finite(st.torque_n_m[i])) refuse("restore: particle " + std::to_string(i) + ": non-finite force");
    if (particles_.frozen(rank_[i]) && !(st.force_n[i] == Vec3{} && st.torque_n_m[i] == Vec3{}))
      refuse("restore: particle " + std::to_string(i) + " is frozen but the state gives it a force");
  }
  std::vector<std::uint32_t> order = st.order;
  if (order.empty()) {
    order.resize(n);
    std::iota(order.begin(), order.end(), 0u);
  }
  if (order.size() != n) refuse("restore: the state orders " + std::to_string(order.size()) + " particles, the simulation has " + std::to_string(n));
  {
    std::vector<std::uint8_t> seen(n, 0);
    for (const std::uint32_t u : order) {
      if (u >= n || seen[u]) refuse("restore: the state's particle order is not a permutation of 0 ... N-1");
      seen[u] = 1;
    }
  }
  // Validate everything before changing anything.
  std::vector<std::size_t> pair_slot;
  pair_slot.reserve(st.pair_histories.size());
  for (const PairHistory& h : st.pair_histories) {
    const std::size_t k = h.i < n && h.j < n ? neighbors_.find(rank_[h.i], rank_[h.j]) : neighbors_.pair_count();
    if (k == neighbors_.pair_count())
      refuse("restore: a tangential spring between particles " + std::to_string(h.i) + " and " + std::to_string(h.j) +
             ", which are not neighbours here (not this simulation's state?)");
    if (!finite(h.history_m)) refuse("restore: a non-finite tangential spring");
    pair_slot.push_back(k);
  }
  for (const WallHistory& h : st.wall_histories)
    if (h.particle >= n || h.wall >= nw || !finite(h.history_m))
      refuse("restore: a wall spring of particle " + std::to_string(h.particle) + " on wall " + std::to_string(h.wall) +
             " that does not fit this simulation");

  take_user_velocities();
  step_ = st.step;
  for (std::size_t i = 0; i < n; ++i) {
    particles_.force_n[rank_[i]] = st.force_n[i];
    particles_.torque_n_m[rank_[i]] = st.torque_n_m[i];
  }
  for (std::size_t w = 0; w < nw; ++w) {
    walls_[w].position_m = st.wall_position_m[w];
    walls_[w].velocity_m_s = st.wall_velocity_m_s[w];
  }
  auto hist = neighbors_.history();
  for (auto& h : hist) h = Vec3{};
  // A spring is stored as seen from the pair's first (lower) slot (NeighborList::relabel).
  for (std::size_t q = 0; q < pair_slot.size(); ++q) {
    const PairHistory& h = st.pair_histories[q];
    hist[pair_slot[q]] = rank_[h.i] < rank_[h.j] ? h.history_m : -h.history_m;
  }
  resize_pair_arrays();  // flags the pairs with a spring
  // wall_touching_ keeps the constructor's flags (its forces are in wall_force_on_particle_ until
  // the next evaluation replaces or clears them) and gains the slots with a spring.
  std::fill(wall_history_.begin(), wall_history_.end(), Vec3{});
  for (const WallHistory& h : st.wall_histories) {
    wall_history_[rank_[h.particle] * nw + h.wall] = h.history_m;
    wall_touching_[rank_[h.particle] * nw + h.wall] = 1;
  }
  for (std::size_t wi = 0; wi < nw; ++wi) planes_[wi] = plane_of(walls_[wi]);
  // The saved internal order: it sets the order of every force sum until the next sort.
  if (order != order_) apply_order(order);
  user_stale_ = true;
  user_neighbors_stale_ = true;
  window_reference_j_ = std::max({kinetic_energy().total(), elastic_energy(), energy_floor_j()});
}

// ---- diagnostics ----

KineticEnergy Simulation::Impl::kinetic_energy() const noexcept {
  KineticEnergy e;
  for (const std::uint32_t p : mobile_) {
    e.translational_j += 0.5 * particles_.mass_kg[p] * norm2(particles_.velocity_m_s[p]);
    e.rotational_j += 0.5 * particles_.inertia_kg_m2[p] * norm2(particles_.angular_velocity_rad_s[p]);
  }
  return e;
}

Vec3 Simulation::Impl::momentum() const noexcept {
  Vec3 p{};
  for (const std::uint32_t i : mobile_) p += particles_.mass_kg[i] * particles_.velocity_m_s[i];
  return p;
}

double Simulation::Impl::elastic_energy() const noexcept {
  return std::visit(
      [&](const auto& table) {
        using Law = typename std::decay_t<decltype(table)>::law;
        const auto& x = particles_.position_m;
        const auto& r = particles_.radius_m;
        const auto& mat = particles_.material;
        const auto* laws = table.pairs.data();
        double u = 0.0;
        const auto pi = neighbors_.first();
        const auto pj = neighbors_.neighbors();
        for (std::size_t k = 0; k < neighbors_.pair_count(); ++k) {
          const std::uint32_t i = pi[k], j = pj[k];
          const double delta = r[i] + r[j] - norm(image_(x[j] - x[i]));
          if (delta > 0.0)
            u += Law::elastic_energy_j(laws[mat[i] * material_count_ + mat[j]], contact::effective_radius(r[i], r[j]), delta);
        }
        for (std::size_t i = 0; i < particles_.size(); ++i) {
          for (const Wall& w : walls_) {
            const double delta = r[i] - dot(x[i] - plane_of(w).point_m, wall_normal(w));
            if (delta > 0.0) u += Law::elastic_energy_j(laws[mat[i] * material_count_ + w.material], r[i], delta);
          }
        }
        return u;
      },
      pair_table_);
}

double Simulation::Impl::elastic_normal_force_n(std::uint32_t material_a, std::uint32_t material_b, double r_star_m,
                                                double overlap_m) const noexcept {
  return std::visit(
      [&](const auto& table) {
        using Law = typename std::decay_t<decltype(table)>::law;
        return Law::elastic_force_n(table.pairs[material_a * material_count_ + material_b], r_star_m, overlap_m);
      },
      pair_table_);
}

ContactStatistics Simulation::Impl::contact_statistics() const noexcept {
  ContactStatistics s;
  const auto& x = particles_.position_m;
  const auto& r = particles_.radius_m;
  double sum = 0.0;
  const auto pi = neighbors_.first();
  const auto pj = neighbors_.neighbors();
  auto add = [&](double delta, double d) {
    sum += delta / d;
    s.max_overlap_over_d = std::max(s.max_overlap_over_d, delta / d);
  };
  for (std::size_t k = 0; k < neighbors_.pair_count(); ++k) {
    const std::uint32_t i = pi[k], j = pj[k];
    const double delta = r[i] + r[j] - norm(image_(x[j] - x[i]));
    if (delta > 0.0) {
      ++s.pair_contacts;
      add(delta, r[i] + r[j]);
    }
  }
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    for (const Wall& w : walls_) {
      const double delta = r[i] - dot(x[i] - plane_of(w).point_m, wall_normal(w));
      if (delta > 0.0) {
        ++s.wall_contacts;
        add(delta, 2.0 * r[i]);
      }
    }
  }
  const std::size_t total = s.pair_contacts + s.wall_contacts;
  s.mean_overlap_over_d = total > 0 ? sum / static_cast<double>(total) : 0.0;
  return s;
}

Vec3 Simulation::Impl::wall_force(std::size_t w) const noexcept {
  Vec3 f{};
  const std::size_t nw = walls_.size();
  for (const std::uint32_t p : mobile_) f -= wall_force_on_particle_[p * nw + w];
  return f;
}

double Simulation::Impl::bounded_volume() const noexcept {
  double v = 1.0;
  for (int a = 0; a < 3; ++a) {
    double len = box_.length(a);
    if (!box_.periodic[static_cast<std::size_t>(a)]) {
      double lo = -kInf, hi = kInf;
      for (const Wall& w : walls_) {
        if (w.axis != a) continue;
        if (w.normal_positive) lo = std::max(lo, w.position_m);
        else hi = std::min(hi, w.position_m);
      }
      if (std::isfinite(lo) && std::isfinite(hi)) len = hi - lo;
    }
    v *= len;
  }
  return v;
}

Tensor3 Simulation::Impl::love_weber_stress(double volume_m3) const noexcept {
  const double volume = volume_m3 > 0.0 ? volume_m3 : bounded_volume();
  Tensor3 s{};
  auto add = [&](const Vec3& f, const Vec3& l) {
    const double fa[3] = {f.x, f.y, f.z};
    const double la[3] = {l.x, l.y, l.z};
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) s[a][b] += fa[a] * la[b];
  };
  const auto& x = particles_.position_m;
  const auto pi = neighbors_.first();
  const auto pj = neighbors_.neighbors();
  for (std::size_t k = 0; k < neighbors_.pair_count(); ++k) {
    if (!pair_touching_[k]) continue;
    add(-pair_force_[k], image_(x[pj[k]] - x[pi[k]]));  // force by i on j, branch i -> j
  }
  const std::size_t nw = walls_.size();
  for (const std::uint32_t p : mobile_) {
    for (std::size_t w = 0; w < nw; ++w) {
      const Vec3& f = wall_force_on_particle_[p * nw + w];
      if (f == Vec3{}) continue;
      const Vec3 n = -wall_normal(walls_[w]);  // from the particle to the wall
      const double r = particles_.radius_m[p];
      const double delta = r - dot(x[p] - plane_of(walls_[w]).point_m, wall_normal(walls_[w]));
      add(-f, (r - 0.5 * delta) * n);
    }
  }
  for (auto& row : s)
    for (double& c : row) c /= volume;
  return s;
}

}  // namespace poresift::dem

// ---- Simulation: the public face, forwarding to Impl (one pointer per call; the steps run
// inside Impl on its members) ----
namespace poresift::dem {

Simulation::Simulation(Particles particles, std::vector<contact::Material> materials, std::vector<Wall> walls,
                       bed::Box box, SimulationConfig config)
    : impl_(std::make_unique<Impl>(std::move(particles), std::move(materials), std::move(walls), box, config)) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;
Simulation::Simulation(const Simulation& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Simulation& Simulation::operator=(const Simulation& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}

void Simulation::step() { impl_->step(); }
DynamicState Simulation::dynamic_state() const { return impl_->dynamic_state(); }
void Simulation::restore(const DynamicState& state) { impl_->restore(state); }
void Simulation::run(std::size_t n_steps, const Observer& observer, std::size_t every) {
  impl_->run(n_steps, observer, every, *this);
}
const Particles& Simulation::particles() const noexcept { return impl_->particles(); }
std::span<Vec3> Simulation::velocities_m_s() noexcept { return impl_->velocities_m_s(); }
std::span<Vec3> Simulation::angular_velocities_rad_s() noexcept { return impl_->angular_velocities_rad_s(); }
Simulation::UnorderedKinematics Simulation::unordered_kinematics() noexcept { return impl_->unordered_kinematics(); }
void Simulation::set_servo_target_pressure(std::size_t wall, double pressure_pa) {
  impl_->set_servo_target_pressure(wall, pressure_pa);
}
const std::vector<Wall>& Simulation::walls() const noexcept { return impl_->walls(); }
const std::vector<contact::Material>& Simulation::materials() const noexcept { return impl_->materials(); }
const bed::Box& Simulation::box() const noexcept { return impl_->box(); }
const SimulationConfig& Simulation::config() const noexcept { return impl_->config(); }
const NeighborList& Simulation::neighbor_list() const { return impl_->neighbor_list(); }
std::span<const std::uint32_t> Simulation::order() const noexcept { return impl_->order(); }
std::size_t Simulation::step_count() const noexcept { return impl_->step_count(); }
std::size_t Simulation::neighbor_build_count() const noexcept { return impl_->neighbor_build_count(); }
double Simulation::time_s() const noexcept { return impl_->time_s(); }
const TimeStepReport& Simulation::time_step_report() const noexcept { return impl_->time_step_report(); }
KineticEnergy Simulation::kinetic_energy() const noexcept { return impl_->kinetic_energy(); }
double Simulation::elastic_energy() const noexcept { return impl_->elastic_energy(); }
double Simulation::elastic_normal_force_n(std::uint32_t material_a, std::uint32_t material_b, double r_star_m,
                                          double overlap_m) const noexcept {
  return impl_->elastic_normal_force_n(material_a, material_b, r_star_m, overlap_m);
}
Vec3 Simulation::momentum() const noexcept { return impl_->momentum(); }
ContactStatistics Simulation::contact_statistics() const noexcept { return impl_->contact_statistics(); }
Vec3 Simulation::wall_force(std::size_t w) const noexcept { return impl_->wall_force(w); }
Tensor3 Simulation::love_weber_stress(double volume_m3) const noexcept { return impl_->love_weber_stress(volume_m3); }
double Simulation::bounded_volume() const noexcept { return impl_->bounded_volume(); }

}  // namespace poresift::dem
