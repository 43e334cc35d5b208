#include "poresift/percolation/fines_engine.hpp"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>
#include <variant>
#include <utility>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/dem/neighbor_list.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/timestep.hpp"

namespace poresift::percolation {

namespace {

using contact::CoulombLimit;
using contact::TangentialScheme;

// At most this many bed spheres touching one fine at once. A fine smaller than the bed spheres
// touches at most four or five of them (the pocket it rests in); more is refused.
constexpr std::size_t kSlots = 8;
// Taken off every clearance: the rounding of the distances it is made of is ~1e-17 m.
constexpr double kClearanceMarginM = 1e-12;
// Per step, added to the free-flight displacement bound for rounding (positions < 10 m round by
// < 1e-15 m per step).
constexpr double kStepRoundingM = 1e-15;
// The cycle search (Brent) runs for fines in contact slower than this: trapped ones whose
// damped motion has decayed into round-off, where the state repeats exactly.
constexpr double kCycleSpeedM_s = 1e-9;
// Longest cycle looked for; Brent's window restarts beyond it.
constexpr std::uint32_t kMaxCycle = 1u << 12;
// Free flight: at most this many steps between tests (any number is correct; this only keeps
// the counter exact in a double).
constexpr double kMaxFreeSteps = 1e9;

// No default member initialisers: scratch arrays of slots are then not zeroed (Record{} still
// zeroes its own).
struct Slot {
  std::uint32_t sphere;
  std::uint32_t pad;
  double r_star;   // effective_radius(r_b, r_f), as dem::Simulation stores per pair
  double xi[3];    // tangential history
  Vec3 history() const noexcept { return {xi[0], xi[1], xi[2]}; }
  void set_history(const Vec3& h) noexcept { xi[0] = h.x, xi[1] = h.y, xi[2] = h.z; }
};

// The physical state of a fine at the end of a step: everything the next step reads.
struct Dynamics {
  Vec3 x, v, w, f, t;
  std::uint32_t n_slots = 0;     // bed spheres touching it, sorted by index
  std::uint32_t floor_touching = 0;
  Vec3 floor_xi{};
  Slot slots[kSlots];
};

bool same_state(const Dynamics& a, const Dynamics& b) noexcept {
  return std::memcmp(&a, &b, offsetof(Dynamics, slots)) == 0 &&
         std::memcmp(a.slots, b.slots, sizeof(Slot) * a.n_slots) == 0;
}

constexpr std::uint32_t kContact = 0, kFree = 1;
constexpr std::uint32_t kNotInSet = 0xffffffffu;

// Everything about one fine. Trivially copyable: save_state writes it as bytes. What a step of a
// fine in contact reads comes first and together (constants, then the state; a cache line each),
// the rest after.
struct alignas(64) Record {
  double cf = 0.0, ct = 0.0;  // half_dt * (1/m), half_dt * (1/I), as the DEM forms them
  Vec3 mg;                    // mass * gravity: the DEM's f = mass[p] * g
  double radius = 0.0, mass = 0.0;
  double clearance = 0.0;     // m, from check (bookkeeping: none of it changes the trajectory)
  Vec3 check;                 // where the clearance was measured
  Dynamics d;                 // authoritative, but during a run x and v of a free fine live in its
                              // block's arrays, and a fine of the contact set in the set (stored back)
  std::uint32_t mode = kFree;
  std::uint32_t status = 0;
  double due = 1.0;           // free flight: the step of the next test
  double inertia = 0.0;
  // Statistics.
  std::uint32_t passes = 0;
  std::uint32_t cycle = 0;         // frozen: the period of its state
  std::int64_t entry_step = -1;
  std::int64_t first_exit_step = -1;
  std::int64_t frozen_step = -1;   // frozen: the step at which d was its state (the cycle's anchor)
  // Brent's cycle search.
  std::uint32_t brent_power = 0, brent_lam = 0;
  std::uint32_t still_steps = 0;   // consecutive steps with the position unchanged
  // (Brent's stored state, the tortoise, is kept apart: Impl::tortoises, cold.)
};
static_assert(std::is_trivially_copyable_v<Record>);

std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
double unit(std::uint64_t h) noexcept { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// The distance in doubles between the arrays of a structure of arrays for n entries: n rounded up
// to whole cache lines, and to an odd number of them. At a power-of-two stride (256 fines: 2 KiB)
// the arrays' first lines all fall into two sets of the L1 cache and evict each other (a
// power-of-two block, 256 fines, was then slower than a smaller one, 192: conflict misses).
constexpr std::size_t soa_stride(std::size_t n) noexcept {
  const std::size_t lines = (n + 7) / 8;
  return 8 * (lines % 2 == 0 ? lines + 1 : lines);
}

// The free fines of a block, structure of arrays (one entry per free fine, in any order).
enum Free : std::size_t { X, Y, Z, VX, VY, VZ, AX, AY, AZ, DUE, kFreeArrays };

// The box's periodic axes x and y: the wrap of a position (bed::wrap_coordinate, the DEM's) and the
// minimum image (dem::MinimumImage, the DEM's; z is bounded, never shifted).
struct Periodic {
  double lo_x, lo_y, hi_x, hi_y;
  dem::MinimumImage image;
  void wrap(Vec3& x) const noexcept {
    bed::wrap_coordinate(x.x, lo_x, image.length(0));
    bed::wrap_coordinate(x.y, lo_y, image.length(1));
  }
};

// Each kernel is an always-inline body; simd::Variants makes one function of it per instruction
// set (AVX-512 with 512-bit vectors, AVX2, the x86-64 baseline), and the engine picks the table of
// one set once, at construction (Kernels below). Every variant does the same IEEE operations in
// the same order (no FMA: this file is built with -ffp-contract=off, and neither target enables
// FMA), so all give the same bits.

// Fines in free flight, a whole step: the DEM's arithmetic with the force fixed at m g and the
// torque at zero. Each half kick adds the constant a = (m g) c, the product the DEM forms every
// step, to v; the angular velocity, already through one kick with a zero torque, stays as it
// is. With gravity along z (kVertical: g.x = g.y = +0, so a.x = a.y = +0) the horizontal velocity
// is constant as well (it was passed through one kick on entry) and so is the horizontal drift
// v dt. No test and no wrap here: on a fine's `due` step (which free_steps chose so that nothing
// can touch it, and it cannot leave the box, before) the second half kick is left to the general
// path, which wraps it, tests it and computes its force (which may no longer be m g).
template <bool kVertical>
[[gnu::always_inline]] inline void free_body(double* __restrict h, std::size_t cap, std::size_t begin, std::size_t end,
                                             double dt, double step) noexcept {
  double* __restrict x = h + X * cap;
  double* __restrict y = h + Y * cap;
  double* __restrict z = h + Z * cap;
  double* __restrict vx = h + VX * cap;
  double* __restrict vy = h + VY * cap;
  double* __restrict vz = h + VZ * cap;
  const double* __restrict ax = h + AX * cap;
  const double* __restrict ay = h + AY * cap;
  const double* __restrict az = h + AZ * cap;
  const double* __restrict due = h + DUE * cap;
#pragma omp simd
  for (std::size_t s = begin; s < end; ++s) {
    const bool test = due[s] <= step;
    if constexpr (kVertical) {
      x[s] = x[s] + vx[s] * dt;
      y[s] = y[s] + vy[s] * dt;
    } else {
      const double nvx = vx[s] + ax[s], nvy = vy[s] + ay[s];
      x[s] = x[s] + nvx * dt;
      y[s] = y[s] + nvy * dt;
      vx[s] = test ? nvx : nvx + ax[s];
      vy[s] = test ? nvy : nvy + ay[s];
    }
    const double nvz = vz[s] + az[s];
    z[s] = z[s] + nvz * dt;
    vz[s] = test ? nvz : nvz + az[s];
  }
}

// The touching contacts of a step, structure of arrays, for the vectorised law. i is the bed
// sphere (frozen: v_i = w_i = 0), j the fine, as in dem::Simulation with the bed listed first.
struct Batch {
  std::size_t capacity = 0;
  std::vector<double> data;
  std::vector<Slot*> owner;
  enum : std::size_t { DX, DY, DZ, VX, VY, VZ, WX, WY, WZ, RI, RJ, RS, MS, HX, HY, HZ, FX, FY, FZ, TX, TY, TZ, kN };
  double* a(std::size_t k) noexcept { return data.data() + k * capacity; }
  void reserve(std::size_t n) {
    if (n <= capacity) return;
    capacity = soa_stride(std::max<std::size_t>(n, 2 * capacity));
    data.assign(kN * capacity, 0.0);
    owner.assign(capacity, nullptr);
  }
};

// The contact law across a batch: the same inline functions, argument for argument, as
// dem::Simulation's contact_batch (src/dem/simulation.cpp), lane by lane; IEEE arithmetic without
// contraction gives every lane the bits of the scalar code.
// The law's parameters are copied into a local first: read through the reference, GCC cannot
// prove them loop-invariant against the stores and does not vectorise at all.
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, contact::RollingResistance kRolling>
[[gnu::always_inline]] inline void law_body(Batch& batch, std::size_t count, const typename Law::Pair& law_in,
                                            double dt_s) noexcept {
  const typename Law::Pair law = law_in;
  double* __restrict dx = batch.a(Batch::DX);
  double* __restrict dy = batch.a(Batch::DY);
  double* __restrict dz = batch.a(Batch::DZ);
  double* __restrict vx = batch.a(Batch::VX);
  double* __restrict vy = batch.a(Batch::VY);
  double* __restrict vz = batch.a(Batch::VZ);
  double* __restrict wx = batch.a(Batch::WX);
  double* __restrict wy = batch.a(Batch::WY);
  double* __restrict wz = batch.a(Batch::WZ);
  double* __restrict ri = batch.a(Batch::RI);
  double* __restrict rj = batch.a(Batch::RJ);
  double* __restrict rs = batch.a(Batch::RS);
  double* __restrict ms = batch.a(Batch::MS);
  double* __restrict hx = batch.a(Batch::HX);
  double* __restrict hy = batch.a(Batch::HY);
  double* __restrict hz = batch.a(Batch::HZ);
  double* __restrict fx = batch.a(Batch::FX);
  double* __restrict fy = batch.a(Batch::FY);
  double* __restrict fz = batch.a(Batch::FZ);
  double* __restrict tx = batch.a(Batch::TX);
  double* __restrict ty = batch.a(Batch::TY);
  double* __restrict tz = batch.a(Batch::TZ);
  const contact::SpringDashpotSwitches sw{law.friction, law.rolling_friction, law.coulomb_limit, law.limit_force};
#pragma GCC ivdep
  for (std::size_t c = 0; c < count; ++c) {
    Vec3 xi{hx[c], hy[c], hz[c]};
    contact::ContactForces f = contact::pair_contact<Law, kScheme, kLimit, kLimitForce, kRolling>(
        law, sw, {dx[c], dy[c], dz[c]}, {vx[c], vy[c], vz[c]}, {0.0, 0.0, 0.0}, {wx[c], wy[c], wz[c]}, ri[c], rj[c], dt_s,
        rs[c], ms[c], xi);
    hx[c] = xi.x;
    hy[c] = xi.y;
    hz[c] = xi.z;
    fx[c] = f.force_on_i_n.x;
    fy[c] = f.force_on_i_n.y;
    fz[c] = f.force_on_i_n.z;
    tx[c] = f.torque_on_j_n_m.x;
    ty[c] = f.torque_on_j_n_m.y;
    tz[c] = f.torque_on_j_n_m.z;
  }
}

// The fines in contact that move on their own (in contact with bed spheres only, not slow, no
// lookup due), structure of arrays, ordered by their number of touching spheres, most first: the
// k-th slots of the fines at positions [0, above[k]) are live, so a step of the set is a dense,
// vectorised pass per slot (no gathering into a batch, no per-fine bookkeeping): the drift, the
// contact law of every live slot with the forces summed in slot order (increasing bed-sphere index,
// the DEM's order), the second half kick. What needs more (a lookup, a sphere let go, the rest
// and cycle checks of a slow fine) is done one fine at a time on its record (set_step, look_up);
// a fine on the floor is on the general path (evaluate).
struct ContactSet {
  enum : std::size_t {
    X, Y, Z, VX, VY, VZ, WX, WY, WZ, FX, FY, FZ, TX, TY, TZ,  // its Dynamics
    CF, CT, MGX, MGY, MGZ, RF, MS,                          // constants (MS: the pair's effective mass)
    CX, CY, CZ, CLR,                                        // clearance and where it was measured
    STILLN,                                                 // Record::still_steps
    BRENT,                                                  // 1: Brent's cycle search is on (Record::brent_power)
    STILL, LOOK, SEP, V2,                                   // this step: position unchanged, lookup due,
    kN                                                      //   spheres let go, |v|^2 after the kick
  };
  // Per slot: the bed sphere's centre and radius (the index's values), r*, the history.
  enum : std::size_t { PX, PY, PZ, RI, RS, HX, HY, HZ, kSN };
  static constexpr std::size_t kLanes = 8;  // positions are padded to this (the widest vector)
  std::size_t cap = 0;
  std::vector<double> d;              // kN x cap
  std::vector<double> s;              // kSlots x kSN x cap
  std::vector<std::uint32_t> sphere;  // kSlots x cap
  std::vector<std::uint32_t> fine;    // position -> fine
  std::uint32_t above[kSlots + 1] = {};  // above[k]: how many fines have more than k slots
  void reset(std::size_t fines) {
    cap = soa_stride(fines);  // a multiple of kLanes
    d.assign(kN * cap, 0.0);
    s.assign(kSlots * kSN * cap, 0.0);
    sphere.assign(kSlots * cap, 0);
    fine.assign(cap, 0);
    std::fill(std::begin(above), std::end(above), 0u);
  }
  double* a(std::size_t k) noexcept { return d.data() + k * cap; }
  double* sa(std::size_t slot, std::size_t k) noexcept { return s.data() + (slot * kSN + k) * cap; }
  std::size_t size() const noexcept { return above[0]; }
  std::uint32_t slots_at(std::size_t p) const noexcept {  // the number of slots of the fine at p
    std::uint32_t n = 0;
    while (n < kSlots && above[n] > p) ++n;
    return n;
  }
  std::size_t padded(std::size_t n) const noexcept { return (n + kLanes - 1) / kLanes * kLanes; }
};

// Whether bed::wrap_coordinate_once would not be bed::wrap_coordinate for c: a move of more
// than a box length (or NaN).
[[gnu::always_inline]] inline bool beyond_one_wrap(double c, double lo, double hi, double len) noexcept {
  return !((c - len < hi) & (c + len >= lo));  // & rather than &&: no branch, so it vectorises
}

// The first half of a step of the set: the first half kick, the drift with the wrap, whether
// the position changed, and whether the fine has moved past its clearance (LOOK 1: a lookup is
// due; 2: moved more than a box length, not wrapped): evaluate's arithmetic for a fine in
// contact, lane by lane. (Both passes name every array as a __restrict local, as law_body does:
// GCC vectorises them only when it can see that the arrays do not alias, which restrict on the
// members of a struct of pointers would not tell it.)
[[gnu::always_inline]] inline void set_drift_body(ContactSet& cs, double dt, const Periodic& pb) noexcept {
  const double lo_x = pb.lo_x, hi_x = pb.hi_x, len_x = pb.image.length(0), half_x = pb.image.half(0);
  const double lo_y = pb.lo_y, hi_y = pb.hi_y, len_y = pb.image.length(1), half_y = pb.image.half(1);
  const std::size_t n = cs.padded(cs.size());
  double* __restrict x = cs.a(ContactSet::X);
  double* __restrict y = cs.a(ContactSet::Y);
  double* __restrict z = cs.a(ContactSet::Z);
  double* __restrict vx = cs.a(ContactSet::VX);
  double* __restrict vy = cs.a(ContactSet::VY);
  double* __restrict vz = cs.a(ContactSet::VZ);
  double* __restrict wx = cs.a(ContactSet::WX);
  double* __restrict wy = cs.a(ContactSet::WY);
  double* __restrict wz = cs.a(ContactSet::WZ);
  const double* __restrict fx = cs.a(ContactSet::FX);
  const double* __restrict fy = cs.a(ContactSet::FY);
  const double* __restrict fz = cs.a(ContactSet::FZ);
  const double* __restrict tx = cs.a(ContactSet::TX);
  const double* __restrict ty = cs.a(ContactSet::TY);
  const double* __restrict tz = cs.a(ContactSet::TZ);
  const double* __restrict cf = cs.a(ContactSet::CF);
  const double* __restrict ct = cs.a(ContactSet::CT);
  const double* __restrict cx = cs.a(ContactSet::CX);
  const double* __restrict cy = cs.a(ContactSet::CY);
  const double* __restrict cz = cs.a(ContactSet::CZ);
  const double* __restrict clr = cs.a(ContactSet::CLR);
  double* __restrict still = cs.a(ContactSet::STILL);
  double* __restrict look = cs.a(ContactSet::LOOK);
#pragma omp simd
  for (std::size_t p = 0; p < n; ++p) {
    const double a = cf[p], b = ct[p];
    const double nvx = vx[p] + fx[p] * a, nvy = vy[p] + fy[p] * a, nvz = vz[p] + fz[p] * a;
    wx[p] = wx[p] + tx[p] * b;
    wy[p] = wy[p] + ty[p] * b;
    wz[p] = wz[p] + tz[p] * b;
    vx[p] = nvx;
    vy[p] = nvy;
    vz[p] = nvz;
    double nx = x[p] + nvx * dt, ny = y[p] + nvy * dt;
    const double nz = z[p] + nvz * dt;
    still[p] = (nx == x[p]) & (ny == y[p]) & (nz == z[p]) ? 1.0 : 0.0;
    // A move of more than a box length is left unwrapped for bed::wrap_coordinate on the general path.
    const bool wild = beyond_one_wrap(nx, lo_x, hi_x, len_x) | beyond_one_wrap(ny, lo_y, hi_y, len_y);
    nx = wild ? nx : bed::wrap_coordinate_once(nx, lo_x, hi_x, len_x);
    ny = wild ? ny : bed::wrap_coordinate_once(ny, lo_y, hi_y, len_y);
    x[p] = nx;
    y[p] = ny;
    z[p] = nz;
    const double ex = dem::MinimumImage::nearest(nx - cx[p], half_x, len_x);
    const double ey = dem::MinimumImage::nearest(ny - cy[p], half_y, len_y);
    const double ez = nz - cz[p];
    look[p] = wild ? 2.0 : (ex * ex + ey * ey + ez * ez > clr[p] * clr[p] ? 1.0 : 0.0);
  }
}

// The second half of a step of the set: the forces (gravity, then each live slot in order: the
// contact law as law_body evaluates it, kept only where the sphere still touches), the second
// half kick, |v|^2 and the count of steps without a change of position. A slot whose sphere no
// longer touches adds nothing and keeps its history; SEP counts them (the caller lets them go).
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, contact::RollingResistance kRolling>
[[gnu::always_inline]] inline void set_forces_body(ContactSet& cs, const typename Law::Pair& law_in, double dt_s,
                                                   const Periodic& pb) noexcept {
  const typename Law::Pair law = law_in;
  const double len_x = pb.image.length(0), half_x = pb.image.half(0);
  const double len_y = pb.image.length(1), half_y = pb.image.half(1);
  const std::size_t n = cs.padded(cs.size());
  const double* __restrict x = cs.a(ContactSet::X);
  const double* __restrict y = cs.a(ContactSet::Y);
  const double* __restrict z = cs.a(ContactSet::Z);
  double* __restrict vx = cs.a(ContactSet::VX);
  double* __restrict vy = cs.a(ContactSet::VY);
  double* __restrict vz = cs.a(ContactSet::VZ);
  double* __restrict wx = cs.a(ContactSet::WX);
  double* __restrict wy = cs.a(ContactSet::WY);
  double* __restrict wz = cs.a(ContactSet::WZ);
  double* __restrict fx = cs.a(ContactSet::FX);
  double* __restrict fy = cs.a(ContactSet::FY);
  double* __restrict fz = cs.a(ContactSet::FZ);
  double* __restrict tx = cs.a(ContactSet::TX);
  double* __restrict ty = cs.a(ContactSet::TY);
  double* __restrict tz = cs.a(ContactSet::TZ);
  const double* __restrict cf = cs.a(ContactSet::CF);
  const double* __restrict ct = cs.a(ContactSet::CT);
  const double* __restrict mgx = cs.a(ContactSet::MGX);
  const double* __restrict mgy = cs.a(ContactSet::MGY);
  const double* __restrict mgz = cs.a(ContactSet::MGZ);
  const double* __restrict rf = cs.a(ContactSet::RF);
  const double* __restrict ms = cs.a(ContactSet::MS);
  double* __restrict stilln = cs.a(ContactSet::STILLN);
  const double* __restrict still = cs.a(ContactSet::STILL);
  double* __restrict sep = cs.a(ContactSet::SEP);
  double* __restrict v2 = cs.a(ContactSet::V2);
#pragma omp simd
  for (std::size_t p = 0; p < n; ++p) {
    fx[p] = mgx[p];
    fy[p] = mgy[p];
    fz[p] = mgz[p];
    tx[p] = 0.0;
    ty[p] = 0.0;
    tz[p] = 0.0;
    sep[p] = 0.0;
  }
  const contact::SpringDashpotSwitches sw{law.friction, law.rolling_friction, law.coulomb_limit, law.limit_force};
  for (std::size_t k = 0; k < kSlots && cs.above[k] > 0; ++k) {
    const std::size_t live = cs.above[k];
    const std::size_t nk = cs.padded(live);
    const double* __restrict px = cs.sa(k, ContactSet::PX);
    const double* __restrict py = cs.sa(k, ContactSet::PY);
    const double* __restrict pz = cs.sa(k, ContactSet::PZ);
    const double* __restrict ri = cs.sa(k, ContactSet::RI);
    const double* __restrict rs = cs.sa(k, ContactSet::RS);
    double* __restrict hx = cs.sa(k, ContactSet::HX);
    double* __restrict hy = cs.sa(k, ContactSet::HY);
    double* __restrict hz = cs.sa(k, ContactSet::HZ);
#pragma GCC ivdep
    for (std::size_t p = 0; p < nk; ++p) {
      const double bx = dem::MinimumImage::nearest(x[p] - px[p], half_x, len_x);
      const double by = dem::MinimumImage::nearest(y[p] - py[p], half_y, len_y);
      const double bz = z[p] - pz[p];
      const double r_sum = ri[p] + rf[p];
      const bool touching = bx * bx + by * by + bz * bz < r_sum * r_sum;
      const bool on = p < live && touching;
      Vec3 xi{hx[p], hy[p], hz[p]};
      contact::ContactForces f = contact::pair_contact<Law, kScheme, kLimit, kLimitForce, kRolling>(
          law, sw, {bx, by, bz}, {0.0 - vx[p], 0.0 - vy[p], 0.0 - vz[p]}, {0.0, 0.0, 0.0}, {wx[p], wy[p], wz[p]}, ri[p],
          rf[p], dt_s, rs[p], ms[p], xi);
      hx[p] = on ? xi.x : hx[p];
      hy[p] = on ? xi.y : hy[p];
      hz[p] = on ? xi.z : hz[p];
      fx[p] = on ? fx[p] - f.force_on_i_n.x : fx[p];
      fy[p] = on ? fy[p] - f.force_on_i_n.y : fy[p];
      fz[p] = on ? fz[p] - f.force_on_i_n.z : fz[p];
      tx[p] = on ? tx[p] + f.torque_on_j_n_m.x : tx[p];
      ty[p] = on ? ty[p] + f.torque_on_j_n_m.y : ty[p];
      tz[p] = on ? tz[p] + f.torque_on_j_n_m.z : tz[p];
      sep[p] = p < live && !touching ? sep[p] + 1.0 : sep[p];
    }
  }
#pragma omp simd
  for (std::size_t p = 0; p < n; ++p) {
    const double a = cf[p], b = ct[p];
    const double nvx = vx[p] + fx[p] * a, nvy = vy[p] + fy[p] * a, nvz = vz[p] + fz[p] * a;
    vx[p] = nvx;
    vy[p] = nvy;
    vz[p] = nvz;
    wx[p] = wx[p] + tx[p] * b;
    wy[p] = wy[p] + ty[p] * b;
    wz[p] = wz[p] + tz[p] * b;
    v2[p] = nvx * nvx + nvy * nvy + nvz * nvz;
    stilln[p] = still[p] != 0.0 ? stilln[p] + 1.0 : 0.0;
  }
}

// The kernels of one instruction set, and the table of their addresses.
struct Kernels {
  void (*free_vertical)(double*, std::size_t, std::size_t, std::size_t, double, double) noexcept;
  void (*free_general)(double*, std::size_t, std::size_t, std::size_t, double, double) noexcept;
  // The law's kernels take its pair (a const Law::Pair*) as an address: the table is chosen once,
  // for the law of the configuration, so the engine's loops do not depend on which law it is.
  void (*law)(Batch&, std::size_t, const void*, double) noexcept;
  void (*set_drift)(ContactSet&, double, const Periodic&) noexcept;
  void (*set_forces)(ContactSet&, const void*, double, const Periodic&) noexcept;
  // The floor contact (the rare path, one fine at a time): contact::wall_contact of the law.
  contact::ContactForces (*floor)(const void*, const contact::SphereState&, const contact::PlaneWall&,
                                  TangentialScheme, double, Vec3&) noexcept;
};

// The law's kernels with the pair as an address (the table's signature).
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, contact::RollingResistance kRolling>
[[gnu::always_inline]] inline void law_entry(Batch& b, std::size_t count, const void* law, double dt) noexcept {
  law_body<Law, kScheme, kLimit, kLimitForce, kRolling>(b, count, *static_cast<const typename Law::Pair*>(law), dt);
}
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, contact::RollingResistance kRolling>
[[gnu::always_inline]] inline void set_forces_entry(ContactSet& cs, const void* law, double dt,
                                                    const Periodic& pr) noexcept {
  const auto& pair = *static_cast<const typename Law::Pair*>(law);
  set_forces_body<Law, kScheme, kLimit, kLimitForce, kRolling>(cs, pair, dt, pr);
}
template <class Law>
contact::ContactForces floor_contact(const void* law, const contact::SphereState& sphere,
                                     const contact::PlaneWall& wall, TangentialScheme scheme, double dt_s,
                                     Vec3& xi_m) noexcept {
  return contact::wall_contact<Law>(*static_cast<const typename Law::Pair*>(law), sphere, wall, scheme, dt_s, xi_m);
}

template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, contact::RollingResistance kRolling>
Kernels pick_kernels(simd::Isa isa) noexcept {
  using simd::Variants;
  return {Variants<&free_body<true>>::pick(isa),
          Variants<&free_body<false>>::pick(isa),
          Variants<&law_entry<Law, kScheme, kLimit, kLimitForce, kRolling>>::pick(isa),
          Variants<&set_drift_body>::pick(isa),
          Variants<&set_forces_entry<Law, kScheme, kLimit, kLimitForce, kRolling>>::pick(isa),
          &floor_contact<Law>};
}
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit>
Kernels pick_kernels(simd::Isa v, bool limit_force, contact::RollingResistance rolling) noexcept {
  using R = contact::RollingResistance;
  if (rolling == R::on)
    return limit_force ? pick_kernels<Law, kScheme, kLimit, true, R::on>(v) : pick_kernels<Law, kScheme, kLimit, false, R::on>(v);
  return limit_force ? pick_kernels<Law, kScheme, kLimit, true, R::off>(v) : pick_kernels<Law, kScheme, kLimit, false, R::off>(v);
}
template <class Law>
Kernels pick_kernels(simd::Isa v, TangentialScheme scheme, CoulombLimit limit, bool limit_force,
                     contact::RollingResistance rolling) noexcept {
  using S = TangentialScheme;
  using L = CoulombLimit;
  if (scheme == S::synchronized)
    return limit == L::spring_only ? pick_kernels<Law, S::synchronized, L::spring_only>(v, limit_force, rolling)
                                   : pick_kernels<Law, S::synchronized, L::total_force>(v, limit_force, rolling);
  return limit == L::spring_only ? pick_kernels<Law, S::standard, L::spring_only>(v, limit_force, rolling)
                                 : pick_kernels<Law, S::standard, L::total_force>(v, limit_force, rolling);
}

bool finite(const Vec3& v) noexcept { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("percolation::FinesEngine: " + what); }


}  // namespace

// ---------------------------------------------------------------------------------------------

struct FinesEngine::Impl {
  EngineConfig config;
  BedIndex index;
  std::vector<Record> records;
  std::vector<Dynamics> tortoises;  // Brent's stored state of each fine (Record::brent_*)
  std::size_t step = 0;
  EngineCounters counters;
  TimeStepReport report;
  double reference_d = 0.0;
  double floor_z = 0.0;
  // The configured law's pairs: [0] (bed, fine), i the bed sphere; [1] (fine, floor). The kernels
  // (picked for that law) take them by address.
  contact::PairTables laws;
  const void* pair_law() const noexcept {
    return std::visit([](const auto& t) -> const void* { return &t.pairs[0]; }, laws);
  }
  const void* floor_law() const noexcept {
    return std::visit([](const auto& t) -> const void* { return &t.pairs[1]; }, laws);
  }
  contact::PlaneWall floor_plane;
  Periodic periodic{};
  Kernels kernels{};
  double set_speed2 = 0.0;  // |v|^2 below which a fine of the set is checked for rest and cycles
  bool vertical = false;  // gravity along z: the free flight's horizontal velocity is constant

  // A fine evaluated in a step.
  struct Work {
    std::uint32_t fine = 0;
    bool free = false;        // due free fine (drifted in free_kernel) rather than a fine in contact
    bool looked = false;      // looked up already in look_up (lookup and event are set); from the
                              // contact set (drifted there) or a due free fine
    std::uint8_t event = 0;   // 1: touching the floor (wall), 2: exit
    bool still = false;       // in contact, and its position did not change
    std::int32_t lookup = -1; // its lookup this step (index into Scratch::lookups), or none
    std::uint32_t begin = 0, end = 0;  // its contacts in the batch
  };
  struct Scratch {
    Batch batch;
    std::vector<Work> work;
    std::vector<BedIndex::Query> lookups;
    std::vector<std::uint32_t> next_contact;
    std::vector<std::uint32_t> to_set;   // in contact after evaluate: into the set
    std::vector<std::uint32_t> flagged;
  };
  struct Block {
    Record* rec = nullptr;       // rec[fine - first] for the fines of the block
    Dynamics* tortoise = nullptr;  // the same for their tortoises
    std::size_t first = 0, count = 0;
    std::size_t nf = 0, n_frozen = 0;
    std::size_t stride = 0;                // between the arrays of soa (soa_stride)
    std::vector<double> soa;               // kFreeArrays x stride: the free fines
    std::vector<std::uint32_t> free_fine;  // SoA position -> fine
    std::vector<std::uint32_t> where;      // fine - first -> SoA position (free fines)
    std::vector<std::pair<double, std::uint32_t>> due;  // min-heap of (test step, fine) of the free fines
    std::vector<std::uint32_t> contact;    // the fines in contact, evaluated one by one
    ContactSet set;                        // the fines in contact stepped together (ContactSet)
    std::vector<std::uint32_t> spos;       // fine - first -> position in the set, or kNotInSet
    Record& r(std::uint32_t fine) noexcept { return rec[fine - first]; }
    double* a(std::size_t k) noexcept { return soa.data() + k * stride; }
  };

  Impl(const bed::Bed& bed, const EngineConfig& cfg, double max_fine_radius);

  void load(Block& b) const;
  void store(Block& b) const;
  void add_free(Block& b, std::uint32_t fine, const Vec3& a, double due) const;
  void update_free(Block& b, std::uint32_t fine, const Vec3& a, double due) const;
  void remove_free(Block& b, std::uint32_t fine) const;
  void advance(Block& b, std::size_t step0, std::size_t steps, Scratch& s, EngineCounters& c, bool freeze) const;
  void evaluate(Block& b, Scratch& s, EngineCounters& c, std::size_t step_no, double history_dt, bool initial,
                bool freeze) const;
  BedIndex::Query rescan(Record& r, const Vec3& x, std::size_t step_no, std::uint8_t& event, EngineCounters& c) const;
  void merge_clearance(Record& r, const Vec3& x, double gap) const noexcept;
  double free_steps(const Record& r, const Vec3& x, const Vec3& v, const Vec3& a, const BedIndex::Query& q) const noexcept;
  void reenter(Record& r, std::size_t fine) const noexcept;
  bool stop_if_still(Block& b, std::uint32_t fine, Record& r, EngineCounters& c, std::size_t step_no,
                     bool freeze) const;
  void go_free(Block& b, std::uint32_t fine, Record& r, double due, bool was_free) const;
  bool look_up(Block& b, Scratch& s, EngineCounters& c, Work& w, std::size_t step_no,
               std::size_t in_set = kNotInSet) const;
  void set_fill(Block& b, std::size_t p, std::uint32_t fine) const;
  void set_store(Block& b, std::size_t p) const;
  void set_copy(Block& b, std::size_t from, std::size_t to, std::uint32_t n_slots) const;
  void set_add(Block& b, std::uint32_t fine) const;
  void set_erase(Block& b, std::size_t p) const;
  void set_step(Block& b, Scratch& s, EngineCounters& c, std::size_t step_no, bool freeze) const;
  Dynamics state_now(const Record& r) const;
};

FinesEngine::Impl::Impl(const bed::Bed& bed, const EngineConfig& cfg, double max_fine_radius)
    : config(cfg),
      index(bed, max_fine_radius, cfg.skin_m > 0.0 ? cfg.skin_m : 0.2 * bed.reference_diameter(),
            cfg.cell_m > 0.0 ? cfg.cell_m : 0.3 * bed.reference_diameter()) {
  reference_d = bed.reference_diameter();
  config.skin_m = index.skin();
  if (!(config.cell_m > 0.0)) config.cell_m = 0.3 * reference_d;
  floor_z = std::isnan(config.floor_z_m) ? bed.box.lo.z : config.floor_z_m;
  config.floor_z_m = floor_z;
  const bed::Box& box = index.box();
  bed::Box xy = box;
  xy.periodic[2] = false;  // z is bounded by the floor: never shifted
  periodic = {box.lo.x, box.lo.y, box.lo.x + box.length(0), box.lo.y + box.length(1), dem::MinimumImage(xy)};
  // dem::plane_of(fixed_wall(2, true, floor_z)).
  floor_plane.point_m = Vec3{0.0, 0.0, floor_z};
  floor_plane.normal = Vec3{0.0, 0.0, 1.0};
  floor_plane.velocity_m_s = Vec3{};
  try {
    config.vectorization = simd::resolve(config.vectorization);
  } catch (const std::invalid_argument& e) {
    refuse(e.what());
  }
  std::visit(
      [&](const auto& q) {
        using Law = contact::law_of<std::decay_t<decltype(q)>>;
        if (const std::string problem = Law::validate(q); !problem.empty()) refuse(problem);
        const contact::LawOptions o{config.coulomb_limit, config.limit_force, config.tangential_damping};
        contact::ContactLaws::Table<Law> t;
        t.pairs = {Law::make_pair(config.bed_material, config.fine_material, q, o),
                   Law::make_pair(config.fine_material, config.floor_material, q, o)};
        kernels = pick_kernels<Law>(config.vectorization, config.scheme, config.coulomb_limit, config.limit_force,
                                    contact::rolling_of(t.pairs[0].rolling_friction));
        laws = std::move(t);
      },
      config.law);
  if (config.block_size == 0) config.block_size = 256;
  set_speed2 = std::max(kCycleSpeedM_s, config.rest_speed_m_s) * std::max(kCycleSpeedM_s, config.rest_speed_m_s);
  vertical = config.gravity_m_s2.x == 0.0 && config.gravity_m_s2.y == 0.0 && !std::signbit(config.gravity_m_s2.x) &&
             !std::signbit(config.gravity_m_s2.y);
}

void FinesEngine::Impl::load(Block& b) const {
  b.stride = soa_stride(b.count);
  b.soa.assign(kFreeArrays * b.stride, 0.0);
  b.free_fine.assign(b.count, 0);
  b.where.assign(b.count, 0);
  b.due.clear();
  b.contact.clear();
  b.set.reset(b.count);
  b.spos.assign(b.count, kNotInSet);
  b.nf = b.n_frozen = 0;
  for (std::size_t k = 0; k < b.count; ++k) {
    const Record& r = b.rec[k];
    const auto fine = static_cast<std::uint32_t>(b.first + k);
    if (r.status == static_cast<std::uint32_t>(FineStatus::frozen) ||
        r.status == static_cast<std::uint32_t>(FineStatus::resting))
      ++b.n_frozen;
    if (r.status != static_cast<std::uint32_t>(FineStatus::moving)) continue;
    if (r.mode == kContact) {
      b.contact.push_back(fine);
    } else {
      add_free(b, fine, {r.d.f.x * r.cf, r.d.f.y * r.cf, r.d.f.z * r.cf}, r.due);
    }
  }
}

// The free fines' positions and velocities back into their records, and the set's fines.
void FinesEngine::Impl::store(Block& b) const {
  for (std::size_t p = 0; p < b.set.size(); ++p) set_store(b, p);
  for (std::size_t p = 0; p < b.nf; ++p) {
    Record& r = b.r(b.free_fine[p]);
    r.d.x = {b.a(X)[p], b.a(Y)[p], b.a(Z)[p]};
    r.d.v = {b.a(VX)[p], b.a(VY)[p], b.a(VZ)[p]};
    r.due = b.a(DUE)[p];
  }
}

// A fine becomes free (its record's x and v are current): into the arrays and the schedule.
void FinesEngine::Impl::add_free(Block& b, std::uint32_t fine, const Vec3& a, double due) const {
  const std::size_t p = b.nf++;
  b.free_fine[p] = fine;
  b.where[fine - b.first] = static_cast<std::uint32_t>(p);
  update_free(b, fine, a, due);
}

void FinesEngine::Impl::update_free(Block& b, std::uint32_t fine, const Vec3& a, double due) const {
  Record& r = b.r(fine);
  const std::size_t p = b.where[fine - b.first];
  const double v[kFreeArrays] = {r.d.x.x, r.d.x.y, r.d.x.z, r.d.v.x, r.d.v.y, r.d.v.z, a.x, a.y, a.z, due};
  for (std::size_t k = 0; k < kFreeArrays; ++k) b.a(k)[p] = v[k];
  r.mode = kFree;
  r.due = due;
  b.due.emplace_back(due, fine);
  std::push_heap(b.due.begin(), b.due.end(), std::greater<>());
}

// A due free fine (its record's x and v are current) leaves the arrays.
void FinesEngine::Impl::remove_free(Block& b, std::uint32_t fine) const {
  const std::size_t p = b.where[fine - b.first];
  const std::size_t last = --b.nf;
  if (p != last) {
    for (std::size_t k = 0; k < kFreeArrays; ++k) b.a(k)[p] = b.a(k)[last];
    b.free_fine[p] = b.free_fine[last];
    b.where[b.free_fine[p] - b.first] = static_cast<std::uint32_t>(p);
  }
}

void FinesEngine::Impl::merge_clearance(Record& r, const Vec3& x, double gap) const noexcept {
  const double moved = norm(periodic.image(x - r.check));
  const double left = std::min(r.clearance - moved, gap - kClearanceMarginM);
  r.check = x;
  r.clearance = std::max(0.0, left);
}

// The fine's cell, its candidates tested as the DEM tests a listed pair, the touching ones kept
// (with their history if they touched before), the floor, the free surface, the clearance.
BedIndex::Query FinesEngine::Impl::rescan(Record& r, const Vec3& x, std::size_t step_no, std::uint8_t& event,
                                         EngineCounters& c) const {
  ++c.rescans;
  const BedIndex::Query q = index.query(x);
  c.rescan_candidates += q.candidates.size();
  const Vec3* pos = index.positions().data();
  const double* rad = index.radii().data();
  const double rf = r.radius;
  double clearance = q.unlisted_clearance_m;
  Slot fresh[kSlots];
  std::uint32_t n = 0, old = 0;
  for (const std::uint32_t b : q.candidates) {
    const Vec3 d = periodic.image(x - pos[b]);
    const double r_sum = rad[b] + rf;
    const double n2 = norm2(d);
    if (!(n2 < r_sum * r_sum)) {
      const double reach = r_sum + clearance;
      if (n2 < reach * reach) clearance = std::sqrt(n2) - r_sum;
      continue;
    }
    if (n == kSlots) throw std::runtime_error("percolation::FinesEngine: a fine touches more than 8 bed spheres");
    while (old < r.d.n_slots && r.d.slots[old].sphere < b) ++old;
    Slot& sl = fresh[n++];
    sl.sphere = b;
    sl.pad = 0;
    sl.r_star = contact::effective_radius(rad[b], rf);
    if (old < r.d.n_slots && r.d.slots[old].sphere == b) {  // still touching: its history goes on
      sl.xi[0] = r.d.slots[old].xi[0];
      sl.xi[1] = r.d.slots[old].xi[1];
      sl.xi[2] = r.d.slots[old].xi[2];
    } else {
      sl.xi[0] = sl.xi[1] = sl.xi[2] = 0.0;
    }
  }
  std::copy(fresh, fresh + n, r.d.slots);
  r.d.n_slots = n;
  // The floor: dem::Simulation's test, dot(x - point, normal) >= r: not touching.
  const double dist = dot(x - floor_plane.point_m, floor_plane.normal);
  if (dist < rf) {
    if (config.floor_mode == FloorMode::wall) {
      if (!r.d.floor_touching) r.d.floor_xi = Vec3{};
      r.d.floor_touching = 1;
      if (r.first_exit_step < 0) {  // reached the floor: its exit, although it stays
        r.first_exit_step = static_cast<std::int64_t>(step_no);
        r.passes = 1;
      }
    } else {
      event = 2;
    }
  } else {
    r.d.floor_touching = 0;
    r.d.floor_xi = Vec3{};
    clearance = std::min(clearance, dist - rf);
  }
  if (r.entry_step < 0) {
    if (x.z < index.bed_top()) r.entry_step = static_cast<std::int64_t>(step_no);
    else clearance = std::min(clearance, x.z - index.bed_top());
  }
  r.check = x;
  r.clearance = std::max(0.0, clearance - kClearanceMarginM);
  return q;
}

// How many steps a fine in free flight may take untested. Its exact path (within rounding) is
// x_j = x + j dt v + j^2 dt a, v its velocity at the end of this step and a the velocity one half
// kick adds: the parabola x(s) = x + s v + s^2 G, s = j dt, G = a / dt, which stays within
// g s^2 (g = |G|) of the line x + s v. Bounds on the time before anything can touch it:
//   unlisted spheres: |x(s) - x| <= s |v| + g s^2 stays below the index's clearance
//     (bed_index.hpp) until S_max;
//   a candidate sphere at p = x - c, of reach r_b + r_f: the distance to its centre along the
//     line, L(s) = |p + s v|, is convex, so L(s) >= |p| + s b with b = p.v / |p|, and the gap is
//     at least gamma + b s - g s^2 (gamma = |p| - reach); it stays positive until the root
//     (b + sqrt(b^2 + 4 g gamma)) / (2 g). Head-on this is the arrival time; sideways or
//     moving away it is the time gravity needs to bend the path onto the sphere;
//   the floor and the free surface (for the entry time): the same with the height and v.z.
// Rounding adds 1e-15 m per step and 1e-12 m in all. The test is on the step after the last safe one.
double FinesEngine::Impl::free_steps(const Record& r, const Vec3& x, const Vec3& v, const Vec3& a,
                                     const BedIndex::Query& q) const noexcept {
  const double dt = config.dt_s;
  const double speed = norm(v);
  const double g = (1.0 + 1e-9) * norm(a) / dt;
  const double drift = kStepRoundingM / dt;  // the rounding, as a speed
  const double lin = (1.0 + 1e-9) * speed + drift;
  const double room = q.unlisted_clearance_m - kClearanceMarginM;
  if (!(room > 0.0)) return 1.0;
  // Positive root of gamma + b s - k s^2 = 0 (gamma > 0); for k = 0, gamma / -b if b < 0.
  auto root = [](double gamma, double b, double k) {
    if (!(gamma > 0.0)) return 0.0;
    if (k > 0.0) return 2.0 * gamma / (std::sqrt(b * b + 4.0 * k * gamma) - b);  // the stable form
    return b < 0.0 ? gamma / -b : std::numeric_limits<double>::infinity();
  };
  double safe = std::min(root(room, -lin, g), kMaxFreeSteps * dt);  // S_max
  // Planes first, each with the acceleration along its own axis (cheap, and they shorten the
  // horizon the spheres are then tested against): the floor, the free surface (entry time), and
  // the periodic faces, which a fine may cross only on its test step (it is wrapped there, as the
  // DEM wraps it).
  const double gx = (1.0 + 1e-9) * std::abs(a.x) / dt, gy = (1.0 + 1e-9) * std::abs(a.y) / dt;
  const double gz = (1.0 + 1e-9) * std::abs(a.z) / dt;
  safe = std::min(safe, root(x.z - floor_z - r.radius - kClearanceMarginM, v.z - drift, gz));
  if (r.entry_step < 0) safe = std::min(safe, root(x.z - index.bed_top() - kClearanceMarginM, v.z - drift, gz));
  safe = std::min(safe, root(x.x - periodic.lo_x, v.x - drift, gx));
  safe = std::min(safe, root(periodic.hi_x - x.x, -v.x - drift, gx));
  safe = std::min(safe, root(x.y - periodic.lo_y, v.y - drift, gy));
  safe = std::min(safe, root(periodic.hi_y - x.y, -v.y - drift, gy));
  const Vec3* pos = index.positions().data();
  const double* rad = index.radii().data();
  for (const std::uint32_t k : q.candidates) {
    const Vec3 p = periodic.image(x - pos[k]);
    const double reach = rad[k] + r.radius + kClearanceMarginM;
    const double n2 = norm2(p);
    const double far = reach + safe * (lin + g * safe);  // farther: not reachable before `safe`
    if (n2 > far * far) continue;
    const double dist = std::sqrt(n2);
    safe = std::min(safe, root(dist - reach, dot(p, v) / dist - drift, g));
  }
  const double steps = std::floor(safe / dt * (1.0 - 1e-12));
  return std::clamp(steps, 0.0, kMaxFreeSteps) + 1.0;
}

void FinesEngine::Impl::reenter(Record& r, std::size_t fine) const noexcept {
  const Vec3 x = release_point(index.box(), config.release, config.first_fine + fine, r.passes, r.radius);
  r.d = Dynamics{};
  r.d.x = x;
  r.d.f = r.mg;
  r.check = x;
  r.clearance = 0.0;
  r.mode = kFree;
  r.brent_power = 0;
  r.still_steps = 0;
  r.due = 0.0;  // looked up at the next step
}

// What becomes of a fine in contact at the end of its step, once its still steps are counted:
// at rest for good (EngineConfig::rest_window_steps), frozen in a fixed point or cycle of its
// whole state (Brent's search, once it has come nearly to rest), or neither (false).
bool FinesEngine::Impl::stop_if_still(Block& b, std::uint32_t fine, Record& r, EngineCounters& c, std::size_t step_no,
                                      bool freeze) const {
  const Dynamics& d = r.d;
  const double v2 = norm2(d.v);
  if (config.rest_window_steps > 0 && r.still_steps >= config.rest_window_steps &&
      d.n_slots + d.floor_touching >= config.rest_min_contacts && v2 < config.rest_speed_m_s * config.rest_speed_m_s) {
    r.status = static_cast<std::uint32_t>(FineStatus::resting);
    r.frozen_step = static_cast<std::int64_t>(step_no);
    ++c.rested;
    ++b.n_frozen;
    return true;
  }
  if (freeze && v2 < kCycleSpeedM_s * kCycleSpeedM_s) {
    Dynamics& tortoise = b.tortoise[fine - b.first];
    if (r.brent_power == 0) {
      r.brent_power = 1;
      r.brent_lam = 0;
      tortoise = d;
    } else {
      ++r.brent_lam;
      if (same_state(d, tortoise)) {
        r.status = static_cast<std::uint32_t>(FineStatus::frozen);
        r.cycle = r.brent_lam;
        r.frozen_step = static_cast<std::int64_t>(step_no);
        ++c.fixed_points;
        ++b.n_frozen;
        return true;
      }
      if (r.brent_lam == r.brent_power) {
        tortoise = d;
        r.brent_power = r.brent_power >= kMaxCycle ? 1 : 2 * r.brent_power;
        r.brent_lam = 0;
      }
    }
  } else {
    r.brent_power = 0;
  }
  return false;
}

// A fine that touches nothing at the end of its step (r.d current, its force m g) flies free
// until `due`.
void FinesEngine::Impl::go_free(Block& b, std::uint32_t fine, Record& r, double due, bool was_free) const {
  Dynamics& d = r.d;
  r.brent_power = 0;
  r.still_steps = 0;
  const Vec3 a{d.f.x * r.cf, d.f.y * r.cf, d.f.z * r.cf};
  if (vertical) {  // the one kick that makes the horizontal velocity constant (free_kernel)
    d.v.x = d.v.x + a.x;
    d.v.y = d.v.y + a.y;
  }
  if (was_free) update_free(b, fine, a, due);
  else add_free(b, fine, a, due);
}

// The lookup of a fine due for one (a free fine due for a test, or a fine of the set that has
// moved past its clearance; its record current and drifted), and what can be finished here:
// touching nothing, its step is gravity alone (evaluate's arithmetic) and it flies on; touching
// bed spheres only, it joins the set (or stays at its place in_set, its record stored, when its
// number of contacts is the same), whose step computes its forces as evaluate would. True then;
// false when evaluate must go on from this lookup (the floor; w.looked is set).
bool FinesEngine::Impl::look_up(Block& b, Scratch& s, EngineCounters& c, Work& w, std::size_t step_no,
                                std::size_t in_set) const {
  Record& r = b.r(w.fine);
  Dynamics& d = r.d;
  w.looked = true;
  w.lookup = static_cast<std::int32_t>(s.lookups.size());
  s.lookups.push_back(rescan(r, d.x, step_no, w.event, c));
  const bool was_in_set = in_set != kNotInSet;
  if (was_in_set && w.event == 0 && !d.floor_touching && d.n_slots == b.set.slots_at(in_set)) {
    set_fill(b, in_set, w.fine);  // the new contacts and clearance in place; STILL stays
    return true;
  }
  if (was_in_set) set_erase(b, in_set);
  if (w.event != 0 || d.floor_touching) return false;
  if (d.n_slots == 0) {
    const Vec3 f = r.mg;
    const Vec3 t{};
    d.f = f;
    d.t = t;
    d.v = {d.v.x + f.x * r.cf, d.v.y + f.y * r.cf, d.v.z + f.z * r.cf};
    d.w = {d.w.x + t.x * r.ct, d.w.y + t.y * r.ct, d.w.z + t.z * r.ct};
    const Vec3 a{f.x * r.cf, f.y * r.cf, f.z * r.cf};
    go_free(b, w.fine, r, static_cast<double>(step_no) + free_steps(r, d.x, d.v, a, s.lookups.back()), w.free);
    return true;
  }
  if (w.free) {  // from free flight into contact: no still steps (evaluate's rule)
    remove_free(b, w.fine);
    r.mode = kContact;
    r.still_steps = 0;
  }
  set_add(b, w.fine);
  b.set.a(ContactSet::STILL)[b.spos[w.fine - b.first]] = !w.free && w.still ? 1.0 : 0.0;
  return true;
}

// The fine's record into position p of the set.
void FinesEngine::Impl::set_fill(Block& b, std::size_t p, std::uint32_t fine) const {
  ContactSet& cs = b.set;
  const Record& r = b.r(fine);
  const Dynamics& d = r.d;
  const double m_star = contact::effective_mass(std::numeric_limits<double>::infinity(), r.mass);
  const double v[ContactSet::STILL] = {d.x.x,   d.x.y,   d.x.z,   d.v.x,   d.v.y,   d.v.z,    d.w.x,   d.w.y,
                                       d.w.z,   d.f.x,   d.f.y,   d.f.z,   d.t.x,   d.t.y,    d.t.z,   r.cf,
                                       r.ct,    r.mg.x,  r.mg.y,  r.mg.z,  r.radius, m_star,  r.check.x, r.check.y,
                                       r.check.z, r.clearance, static_cast<double>(r.still_steps),
                                       r.brent_power != 0 ? 1.0 : 0.0};
  for (std::size_t k = 0; k < ContactSet::STILL; ++k) cs.a(k)[p] = v[k];
  const Vec3* pos = index.positions().data();
  const double* rad = index.radii().data();
  for (std::uint32_t q = 0; q < d.n_slots; ++q) {
    const Slot& sl = d.slots[q];
    const double sv[ContactSet::kSN] = {pos[sl.sphere].x, pos[sl.sphere].y, pos[sl.sphere].z, rad[sl.sphere],
                                        sl.r_star,        sl.xi[0],         sl.xi[1],         sl.xi[2]};
    for (std::size_t k = 0; k < ContactSet::kSN; ++k) cs.sa(q, k)[p] = sv[k];
    cs.sphere[q * cs.cap + p] = sl.sphere;
  }
  cs.fine[p] = fine;
  b.spos[fine - b.first] = static_cast<std::uint32_t>(p);
}

// Position p of the set back into its fine's record.
void FinesEngine::Impl::set_store(Block& b, std::size_t p) const {
  ContactSet& cs = b.set;
  Record& r = b.r(cs.fine[p]);
  Dynamics& d = r.d;
  auto at = [&](std::size_t k) { return cs.a(k)[p]; };
  d.x = {at(ContactSet::X), at(ContactSet::Y), at(ContactSet::Z)};
  d.v = {at(ContactSet::VX), at(ContactSet::VY), at(ContactSet::VZ)};
  d.w = {at(ContactSet::WX), at(ContactSet::WY), at(ContactSet::WZ)};
  d.f = {at(ContactSet::FX), at(ContactSet::FY), at(ContactSet::FZ)};
  d.t = {at(ContactSet::TX), at(ContactSet::TY), at(ContactSet::TZ)};
  r.check = {at(ContactSet::CX), at(ContactSet::CY), at(ContactSet::CZ)};
  r.clearance = at(ContactSet::CLR);
  r.still_steps = static_cast<std::uint32_t>(at(ContactSet::STILLN));
  const std::uint32_t n = cs.slots_at(p);
  d.n_slots = n;
  for (std::uint32_t q = 0; q < n; ++q) {
    Slot& sl = d.slots[q];
    sl.sphere = cs.sphere[q * cs.cap + p];
    sl.pad = 0;
    sl.r_star = cs.sa(q, ContactSet::RS)[p];
    sl.xi[0] = cs.sa(q, ContactSet::HX)[p];
    sl.xi[1] = cs.sa(q, ContactSet::HY)[p];
    sl.xi[2] = cs.sa(q, ContactSet::HZ)[p];
  }
  d.floor_touching = 0;
  r.mode = kContact;
}

void FinesEngine::Impl::set_copy(Block& b, std::size_t from, std::size_t to, std::uint32_t n_slots) const {
  ContactSet& cs = b.set;
  for (std::size_t k = 0; k < ContactSet::kN; ++k) cs.a(k)[to] = cs.a(k)[from];
  for (std::uint32_t q = 0; q < n_slots; ++q) {
    for (std::size_t k = 0; k < ContactSet::kSN; ++k) cs.sa(q, k)[to] = cs.sa(q, k)[from];
    cs.sphere[q * cs.cap + to] = cs.sphere[q * cs.cap + from];
  }
  cs.fine[to] = cs.fine[from];
  b.spos[cs.fine[to] - b.first] = static_cast<std::uint32_t>(to);
}

// Into the set, at the end of the group of its number of slots: the first fine of each smaller
// group moves to that group's end to make room.
void FinesEngine::Impl::set_add(Block& b, std::uint32_t fine) const {
  ContactSet& cs = b.set;
  const std::uint32_t n = b.r(fine).d.n_slots;
  std::size_t hole = cs.above[0];
  for (std::uint32_t g = 1; g < n; ++g) {
    const std::size_t first = cs.above[g];
    if (first != hole) set_copy(b, first, hole, g);
    hole = first;
  }
  set_fill(b, hole, fine);
  for (std::uint32_t k = 0; k < n; ++k) ++cs.above[k];
}

// Out of the set (its record is not touched): the last fine of its group fills its place, the
// last of each smaller group the place so freed.
void FinesEngine::Impl::set_erase(Block& b, std::size_t p) const {
  ContactSet& cs = b.set;
  const std::uint32_t n = cs.slots_at(p);
  b.spos[cs.fine[p] - b.first] = kNotInSet;
  std::size_t hole = p;
  for (std::uint32_t g = n; g >= 1; --g) {
    const std::size_t last = cs.above[g - 1] - 1;
    if (last != hole) set_copy(b, last, hole, g);
    hole = last;
  }
  for (std::uint32_t k = 0; k < n; ++k) --cs.above[k];
}

// The end of a step of the set (set_forces has run), for the fines that need more than the
// arithmetic: the spheres let go (no force, no history: the DEM's rule; the clearance learns their
// gap), free flight when none is left, and for the slow ones the rest and cycle checks on their
// state, stored into the record (the record is then current; it leaves the set when it stops).
void FinesEngine::Impl::set_step(Block& b, Scratch& s, EngineCounters& c, std::size_t step_no, bool freeze) const {
  ContactSet& cs = b.set;
  const std::size_t n = cs.size();
  std::uint64_t live = 0;
  for (std::size_t k = 0; k < kSlots; ++k) live += cs.above[k];
  const double* sep = cs.a(ContactSet::SEP);
  const double* v2 = cs.a(ContactSet::V2);
  s.flagged.clear();
  const double* brent = cs.a(ContactSet::BRENT);
  for (std::size_t p = 0; p < n; ++p) {
    live -= static_cast<std::uint64_t>(sep[p]);
    if (sep[p] != 0.0 || v2[p] < set_speed2 || brent[p] != 0.0) s.flagged.push_back(cs.fine[p]);
  }
  c.pair_evaluations += live;
  if (s.flagged.empty()) return;
  const Vec3* pos = index.positions().data();
  const double* rad = index.radii().data();
  const double step_d = static_cast<double>(step_no);
  for (const std::uint32_t fine : s.flagged) {
    const std::size_t p = b.spos[fine - b.first];
    const bool let_go = cs.a(ContactSet::SEP)[p] != 0.0;
    set_store(b, p);
    Record& r = b.r(fine);
    Dynamics& d = r.d;
    if (!let_go) {  // slow (or was): the rest and cycle checks on the state just stored
      if (stop_if_still(b, fine, r, c, step_no, freeze)) set_erase(b, p);
      else cs.a(ContactSet::BRENT)[p] = r.brent_power != 0 ? 1.0 : 0.0;
      continue;
    }
    set_erase(b, p);
    std::uint32_t kept = 0;
    for (std::uint32_t q = 0; q < d.n_slots; ++q) {
      const Slot sl = d.slots[q];
      const Vec3 br = periodic.image(d.x - pos[sl.sphere]);
      const double r_sum = rad[sl.sphere] + r.radius;
      const double n2 = norm2(br);
      if (!(n2 < r_sum * r_sum)) {
        merge_clearance(r, d.x, std::sqrt(n2) - r_sum);
        continue;
      }
      d.slots[kept++] = sl;
    }
    d.n_slots = kept;
    if (kept == 0) {
      go_free(b, fine, r, step_d + 1.0, false);
      continue;
    }
    if (!stop_if_still(b, fine, r, c, step_no, freeze)) set_add(b, fine);
  }
}

// One step of the fines of s.work: those in contact outside the set drift here
// (dem::Simulation::drift's arithmetic, on the record); those looked up already (look_up) have
// drifted in the set or in free_kernel; then their
// contacts, the law across the block (vectorised), the forces (dem::Simulation::finish_particles:
// gravity, the pairs in (i, j) order with the bed sphere as i, the floor), the second half kick,
// and what becomes of each: in contact, free (with its next test step), passed, frozen or at
// rest. initial: the forces at t = 0 only (no drift, no kick, dt = 0 in the history).
void FinesEngine::Impl::evaluate(Block& b, Scratch& s, EngineCounters& c, std::size_t step_no, double history_dt,
                                 bool initial, bool freeze) const {
  const Vec3* pos = index.positions().data();
  const double* rad = index.radii().data();
  const std::size_t n_work = s.work.size();
  s.batch.reserve(n_work * kSlots);
  Batch& bt = s.batch;
  double* bdx = bt.a(Batch::DX);
  double* bdy = bt.a(Batch::DY);
  double* bdz = bt.a(Batch::DZ);
  double* bvx = bt.a(Batch::VX);
  double* bvy = bt.a(Batch::VY);
  double* bvz = bt.a(Batch::VZ);
  double* bwx = bt.a(Batch::WX);
  double* bwy = bt.a(Batch::WY);
  double* bwz = bt.a(Batch::WZ);
  double* bri = bt.a(Batch::RI);
  double* brj = bt.a(Batch::RJ);
  double* brs = bt.a(Batch::RS);
  double* bms = bt.a(Batch::MS);
  double* bhx = bt.a(Batch::HX);
  double* bhy = bt.a(Batch::HY);
  double* bhz = bt.a(Batch::HZ);
  const double dt = config.dt_s;
  const double step_d = static_cast<double>(step_no);
  std::size_t count = 0;

  // Contacts.
  for (std::size_t k = 0; k < n_work; ++k) {
    Work& w = s.work[k];
    if (k + 2 < n_work) {  // the record two ahead: its constants, its state, its first slots
      const char* ahead = reinterpret_cast<const char*>(&b.r(s.work[k + 2].fine));
      __builtin_prefetch(ahead);
      __builtin_prefetch(ahead + 64);
      __builtin_prefetch(ahead + 128);
      __builtin_prefetch(ahead + 192);
      __builtin_prefetch(ahead + 256);
    }
    Record& r = b.r(w.fine);
    Dynamics& d = r.d;
    bool look = initial || w.looked;
    if (!look) {
      // v += (half_dt / m) f, w += (half_dt / I) t, x += dt v, then the wrap.
      const double a = r.cf, bb = r.ct;
      d.v = {d.v.x + d.f.x * a, d.v.y + d.f.y * a, d.v.z + d.f.z * a};
      d.w = {d.w.x + d.t.x * bb, d.w.y + d.t.y * bb, d.w.z + d.t.z * bb};
      Vec3 nx{d.x.x + d.v.x * dt, d.x.y + d.v.y * dt, d.x.z + d.v.z * dt};
      w.still = nx == d.x;
      periodic.wrap(nx);
      d.x = nx;
      look = norm2(periodic.image(nx - r.check)) > r.clearance * r.clearance;
    }
    const Vec3 x = d.x;
    w.begin = static_cast<std::uint32_t>(count);
    if (look) {
      if (!w.looked) {
        w.lookup = static_cast<std::int32_t>(s.lookups.size());
        s.lookups.push_back(rescan(r, x, step_no, w.event, c));
      }
      if (w.event == 2) {
        w.end = w.begin;
        continue;
      }
    }
    const double rf = r.radius;
    const Vec3 v = d.v, om = d.w;
    const double m_star = contact::effective_mass(std::numeric_limits<double>::infinity(), r.mass);
    const std::uint32_t n_slots = d.n_slots;
    std::uint32_t kept = 0;
    for (std::uint32_t q = 0; q < n_slots; ++q) {
      const Slot& sl = d.slots[q];
      const Vec3 br = periodic.image(x - pos[sl.sphere]);
      const double r_sum = rad[sl.sphere] + rf;
      const double n2 = norm2(br);
      if (!(n2 < r_sum * r_sum)) {  // separated: no force, no history (the DEM's rule)
        merge_clearance(r, x, std::sqrt(n2) - r_sum);
        continue;
      }
      if (kept != q) d.slots[kept] = sl;
      Slot& live = d.slots[kept++];
      bdx[count] = br.x;
      bdy[count] = br.y;
      bdz[count] = br.z;
      // v_i - v_j with the frozen bed sphere's v_i = +0, as dem::Simulation holds it.
      bvx[count] = 0.0 - v.x;
      bvy[count] = 0.0 - v.y;
      bvz[count] = 0.0 - v.z;
      bwx[count] = om.x;
      bwy[count] = om.y;
      bwz[count] = om.z;
      bri[count] = rad[live.sphere];
      brj[count] = rf;
      brs[count] = live.r_star;
      bms[count] = m_star;
      bhx[count] = live.xi[0];
      bhy[count] = live.xi[1];
      bhz[count] = live.xi[2];
      bt.owner[count] = &live;
      ++count;
    }
    d.n_slots = kept;
    if (d.floor_touching && !look) {
      const double dist = dot(x - floor_plane.point_m, floor_plane.normal);
      if (!(dist < rf)) {
        d.floor_touching = 0;
        d.floor_xi = Vec3{};
        merge_clearance(r, x, dist - rf);
      }
    }
    if (d.floor_touching) w.event = 1;
    w.end = static_cast<std::uint32_t>(count);
  }

  // The law, vectorised across the block's contacts.
  if (count > 0) kernels.law(bt, count, pair_law(), history_dt);
  c.pair_evaluations += count;
  const double* bfx = bt.a(Batch::FX);
  const double* bfy = bt.a(Batch::FY);
  const double* bfz = bt.a(Batch::FZ);
  const double* btx = bt.a(Batch::TX);
  const double* bty = bt.a(Batch::TY);
  const double* btz = bt.a(Batch::TZ);
  for (std::size_t q = 0; q < count; ++q) {
    Slot* o = bt.owner[q];
    o->xi[0] = bhx[q];
    o->xi[1] = bhy[q];
    o->xi[2] = bhz[q];
  }

  // Forces, the kick, and the fate of each fine.
  s.next_contact.clear();
  for (Work& w : s.work) {
    Record& r = b.r(w.fine);
    Dynamics& d = r.d;
    if (w.event == 2) {  // reached the floor
      ++r.passes;
      if (r.first_exit_step < 0) r.first_exit_step = static_cast<std::int64_t>(step_no);
      if (config.floor_mode == FloorMode::reenter) {
        reenter(r, w.fine);
        const Vec3 a{r.mg.x * r.cf, r.mg.y * r.cf, r.mg.z * r.cf};
        if (w.free) update_free(b, w.fine, a, step_d + 1.0);
        else add_free(b, w.fine, a, step_d + 1.0);
      } else {
        r.status = static_cast<std::uint32_t>(FineStatus::passed);
        if (w.free) remove_free(b, w.fine);
      }
      continue;
    }
    Vec3 f = r.mg;
    Vec3 t{};
    for (std::uint32_t q = w.begin; q < w.end; ++q) {
      f -= Vec3{bfx[q], bfy[q], bfz[q]};
      t += Vec3{btx[q], bty[q], btz[q]};
    }
    if (w.event == 1) {
      const contact::ContactForces cf = kernels.floor(floor_law(), {d.x, d.v, d.w, r.radius, r.mass}, floor_plane,
                                                      config.scheme, history_dt, d.floor_xi);
      f += cf.force_on_i_n;
      t += cf.torque_on_i_n_m;
      ++c.floor_evaluations;
    }
    d.f = f;
    d.t = t;
    if (!initial) {
      const double a = r.cf, bb = r.ct;
      d.v = {d.v.x + f.x * a, d.v.y + f.y * a, d.v.z + f.z * a};
      d.w = {d.w.x + t.x * bb, d.w.y + t.y * bb, d.w.z + t.z * bb};
    }
    const bool touching = d.n_slots > 0 || d.floor_touching;
    if (!touching) {  // free flight from here
      const Vec3 a{f.x * r.cf, f.y * r.cf, f.z * r.cf};
      go_free(b, w.fine, r,
              step_d + (w.lookup >= 0 ? free_steps(r, d.x, d.v, a, s.lookups[static_cast<std::size_t>(w.lookup)]) : 1.0),
              w.free);
      continue;
    }
    if (w.free) remove_free(b, w.fine);
    r.mode = kContact;
    if (!initial) {
      r.still_steps = !w.free && w.still ? r.still_steps + 1 : 0;
      if (stop_if_still(b, w.fine, r, c, step_no, freeze)) continue;
      if (d.n_slots > 0 && !d.floor_touching) {
        s.to_set.push_back(w.fine);
        continue;
      }
    }
    s.next_contact.push_back(w.fine);
  }
  b.contact.swap(s.next_contact);
}

void FinesEngine::Impl::advance(Block& b, std::size_t step0, std::size_t steps, Scratch& s, EngineCounters& total,
                                bool freeze) const {
  // Counted locally and added once: the blocks' counters sit side by side, and threads writing
  // them every step would share cache lines.
  EngineCounters c;
  struct Flush {
    EngineCounters& to;
    const EngineCounters& from;
    ~Flush() {
      to.fine_steps += from.fine_steps;
      to.integrated_steps += from.integrated_steps;
      to.frozen_steps += from.frozen_steps;
      to.contact_steps += from.contact_steps;
      to.pair_evaluations += from.pair_evaluations;
      to.floor_evaluations += from.floor_evaluations;
      to.rescans += from.rescans;
      to.rescan_candidates += from.rescan_candidates;
      to.fixed_points += from.fixed_points;
      to.rested += from.rested;
    }
  } flush{total, c};
  const double dt = config.dt_s;
  for (std::size_t k = 0; k < steps; ++k) {
    const std::size_t step_no = step0 + k + 1;
    const double step_d = static_cast<double>(step_no);
    const std::size_t n_active = b.nf + b.contact.size() + b.set.size();
    c.fine_steps += n_active + b.n_frozen;
    c.frozen_steps += b.n_frozen;
    c.integrated_steps += n_active;
    if (n_active == 0) {
      // Nothing moves any more: account for the remaining steps at once.
      const std::size_t rest = steps - k - 1;
      c.fine_steps += rest * b.n_frozen;
      c.frozen_steps += rest * b.n_frozen;
      break;
    }
    // A whole step of the free fines (the second half kick of those due is left out).
    (vertical ? kernels.free_vertical : kernels.free_general)(b.soa.data(), b.stride, 0, b.nf, dt, step_d);
    // The set's first half; the lookups of the set's fines that passed their clearance (drifted
    // with the set) and of the free fines due for a test (wrapped here if they left the box:
    // free_steps lets a fine cross a periodic face only on its test step), most finished in
    // look_up; the set's second half; the rest one by one (evaluate), with the fines in contact
    // outside the set.
    const std::size_t nc = b.contact.size();
    c.contact_steps += nc + b.set.size();
    s.work.resize(nc);
    for (std::size_t q = 0; q < nc; ++q) s.work[q] = Work{b.contact[q]};
    s.lookups.clear();
    s.to_set.clear();
    ContactSet& cs = b.set;
    if (cs.size() > 0) {
      kernels.set_drift(cs, dt, periodic);
      s.flagged.clear();
      for (std::size_t p = 0; p < cs.size(); ++p)
        if (cs.a(ContactSet::LOOK)[p] != 0.0) s.flagged.push_back(cs.fine[p]);
      for (const std::uint32_t f : s.flagged) {
        const std::size_t p = b.spos[f - b.first];
        Work w;
        w.fine = f;
        w.still = cs.a(ContactSet::STILL)[p] != 0.0;
        const bool wild = cs.a(ContactSet::LOOK)[p] == 2.0;
        set_store(b, p);
        if (wild) periodic.wrap(b.r(f).d.x);
        if (!look_up(b, s, c, w, step_no, p)) s.work.push_back(w);
      }
    }
    while (!b.due.empty() && b.due.front().first <= step_d) {
      const std::uint32_t f = b.due.front().second;
      std::pop_heap(b.due.begin(), b.due.end(), std::greater<>());
      b.due.pop_back();
      const std::size_t p = b.where[f - b.first];
      Record& r = b.r(f);
      r.d.x = {b.a(X)[p], b.a(Y)[p], b.a(Z)[p]};
      r.d.v = {b.a(VX)[p], b.a(VY)[p], b.a(VZ)[p]};
      periodic.wrap(r.d.x);
      Work w;
      w.fine = f;
      w.free = true;
      if (!look_up(b, s, c, w, step_no)) s.work.push_back(w);
    }
    if (cs.size() > 0) {
      kernels.set_forces(cs, pair_law(), dt, periodic);
      set_step(b, s, c, step_no, freeze);
    }
    if (!s.work.empty()) evaluate(b, s, c, step_no, dt, false, freeze);
    for (const std::uint32_t f : s.to_set) set_add(b, f);
  }
}

Dynamics FinesEngine::Impl::state_now(const Record& r) const {
  if (r.status != static_cast<std::uint32_t>(FineStatus::frozen) || r.cycle <= 1 ||
      static_cast<std::int64_t>(step) <= r.frozen_step)
    return r.d;
  // A cycle of period p anchored at frozen_step: the state now is the anchor's advanced by
  // (step - frozen_step) mod p steps.
  const auto phase = static_cast<std::size_t>((static_cast<std::int64_t>(step) - r.frozen_step) % r.cycle);
  if (phase == 0) return r.d;
  Record copy = r;
  Dynamics unused_tortoise;
  copy.status = static_cast<std::uint32_t>(FineStatus::moving);
  copy.mode = kContact;
  copy.brent_power = 0;
  Block b;
  b.rec = &copy;
  b.tortoise = &unused_tortoise;
  b.first = 0;
  b.count = 1;
  load(b);
  Scratch scratch;
  EngineCounters c;
  advance(b, static_cast<std::size_t>(r.frozen_step), phase, scratch, c, false);
  store(b);
  return copy.d;
}
// ---------------------------------------------------------------------------------------------

FinesEngine::FinesEngine(const bed::Bed& bed, std::vector<Fine> fines, const EngineConfig& config) {
  for (const auto* m : {&config.fine_material, &config.bed_material, &config.floor_material}) {
    const std::string problem = contact::validate_material(*m);
    if (!problem.empty()) refuse(problem);
  }
  if (!(config.dt_s > 0.0) || !std::isfinite(config.dt_s)) refuse("dt_s must be finite and > 0");
  if (!finite(config.gravity_m_s2)) refuse("gravity must be finite");
  if (fines.empty()) refuse("no fines");
  if (fines.size() >= std::numeric_limits<std::uint32_t>::max()) refuse("too many fines");
  if (bed.size() == 0) refuse("the bed has no spheres");
  if (!(config.max_rayleigh_fraction > 0.0)) refuse("max_rayleigh_fraction must be > 0");
  double r_max = 0.0, r_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < fines.size(); ++i) {
    const Fine& f = fines[i];
    if (!finite(f.position_m) || !finite(f.velocity_m_s) || !finite(f.angular_velocity_rad_s))
      refuse("fine " + std::to_string(config.first_fine + i) + ": position and velocities must be finite");
    if (!(f.radius_m > 0.0) || !std::isfinite(f.radius_m)) refuse("fine " + std::to_string(config.first_fine + i) + ": radius must be > 0");
    r_max = std::max(r_max, f.radius_m);
    r_min = std::min(r_min, f.radius_m);
  }
  if (config.population_min_radius_m > 0.0) {
    if (!(config.population_min_radius_m <= r_min && config.population_max_radius_m >= r_max))
      refuse("population_min/max_radius_m must enclose this engine's fine radii");
    r_min = config.population_min_radius_m;
    r_max = config.population_max_radius_m;
  }
  impl_ = std::make_unique<Impl>(bed, config, r_max);
  Impl& m = *impl_;
  if (!std::isfinite(m.floor_z)) refuse("floor_z_m must be finite");
  if (m.config.floor_mode == FloorMode::reenter && !(m.config.release.z_hi_m > m.config.release.z_lo_m))
    refuse("reenter needs a release layer with z_hi_m > z_lo_m");

  // The time step: the guard and the report (file comment).
  {
    TimeStepReport& t = m.report;
    t.rayleigh_time_s = dem::rayleigh_time(r_min, m.config.fine_material);
    t.rayleigh_fraction = m.config.dt_s / t.rayleigh_time_s;
    const double m_min = dem::sphere_mass(r_min, m.config.fine_material.density_kg_m3);
    const double r_star = contact::effective_radius(bed.min_radius(), r_min);
    // E* of the bed and fine materials (Hertz-Mindlin's, whatever the law: the impact-time scale).
    const double e_star =
        contact::effective_modulus(contact::elastic(m.config.bed_material), contact::elastic(m.config.fine_material));
    t.hertz_time_1m_s_s = dem::hertz_contact_time(m_min, r_star, e_star, 1.0);
    t.hertz_time_01m_s_s = dem::hertz_contact_time(m_min, r_star, e_star, 0.1);
    t.steps_per_contact_1m_s = t.hertz_time_1m_s_s / m.config.dt_s;
    t.steps_per_contact_01m_s = t.hertz_time_01m_s_s / m.config.dt_s;
    // What the guard takes its fraction of, as the law says (dem/timestep.hpp, as dem::Simulation's
    // guard): the Rayleigh time above, or the law's contact time of the smallest fine on the
    // smallest bed sphere (pair 0; the bed is frozen, so m* is the fine's mass) and on the floor
    // (pair 1, r* = r).
    dem::TimeStepReport basis;
    basis.rayleigh_time_s = t.rayleigh_time_s;
    const double m_star = contact::effective_mass(std::numeric_limits<double>::infinity(), m_min);
    const dem::LawContact contacts[] = {{0, m_star, r_star}, {1, m_star, r_min}};
    dem::apply_law_basis(basis, m.laws, contacts);
    t.basis = basis.basis;
    t.contact_time_s = basis.contact_time_s;
    t.contact_time_name = basis.contact_time_name;
    const double fraction = m.config.max_rayleigh_fraction;
    const bool rayleigh = t.basis == contact::TimeStepBasis::rayleigh;
    const double basis_time = rayleigh ? t.rayleigh_time_s : t.contact_time_s;
    t.basis_fraction = m.config.dt_s / basis_time;
    t.largest_safe_dt_s = dem::largest_safe_time_step(basis, fraction);
    if (std::isfinite(fraction) && t.basis_fraction > fraction) {
      std::ostringstream s;
      s.precision(4);
      s << "time step " << m.config.dt_s << " s is " << t.basis_fraction << " of the smallest "
        << (rayleigh ? std::string("fine's Rayleigh time") : std::string(t.contact_time_name) + " of a fine")
        << " " << basis_time << " s; the fines engine allows up to " << fraction << " (largest safe value "
        << t.largest_safe_dt_s << " s)";
      refuse(s.str());
    }
  }

  const double half_dt = 0.5 * m.config.dt_s;
  const bed::Box& box = m.index.box();
  m.records.resize(fines.size());
  m.tortoises.assign(fines.size(), Dynamics{});
  for (std::size_t i = 0; i < fines.size(); ++i) {
    Record& r = m.records[i];
    r = Record{};
    Vec3 x = fines[i].position_m;
    for (int a = 0; a < 2; ++a) {  // wrapped as dem::Simulation's constructor wraps
      double& c = bed::coordinate(x, a);
      const double lo = bed::coordinate(box.lo, a);
      const double len = box.length(a);
      c -= len * std::floor((c - lo) / len);
      if (c >= lo + len) c = lo;
    }
    if (!(x.z - m.floor_z > 0.0)) refuse("fine " + std::to_string(config.first_fine + i) + " is not above the floor");
    r.d.x = x;
    r.d.v = fines[i].velocity_m_s;
    r.d.w = fines[i].angular_velocity_rad_s;
    r.radius = fines[i].radius_m;
    r.mass = dem::sphere_mass(r.radius, m.config.fine_material.density_kg_m3);
    r.inertia = dem::solid_sphere_inertia(r.mass, r.radius);
    r.cf = half_dt * (1.0 / r.mass);
    r.ct = half_dt * (1.0 / r.inertia);
    r.mg = r.mass * m.config.gravity_m_s2;
    r.d.f = r.mg;
    r.check = x;
    r.mode = kContact;  // evaluated below like a fine in contact
  }
  // The forces at t = 0, with no history increment (dt = 0), as dem::Simulation's constructor
  // computes them; then each fine's mode.
  Impl::Scratch scratch;
  for (std::size_t first = 0; first < m.records.size(); first += m.config.block_size) {
    Impl::Block b;
    b.rec = m.records.data() + first;
    b.tortoise = m.tortoises.data() + first;
    b.first = first;
    b.count = std::min(m.config.block_size, m.records.size() - first);
    m.load(b);
    scratch.work.clear();
    scratch.lookups.clear();
    for (const std::uint32_t f : b.contact) scratch.work.push_back(Impl::Work{f});
    m.evaluate(b, scratch, m.counters, 0, 0.0, true, false);
    m.store(b);
  }
  m.counters = EngineCounters{};
}

FinesEngine::~FinesEngine() = default;
FinesEngine::FinesEngine(FinesEngine&&) noexcept = default;
FinesEngine& FinesEngine::operator=(FinesEngine&&) noexcept = default;

void FinesEngine::run(std::size_t n_steps) {
  Impl& m = *impl_;
  if (n_steps == 0) return;
  const std::size_t n_blocks = (m.records.size() + m.config.block_size - 1) / m.config.block_size;
  const int threads = m.config.threads > 0 ? m.config.threads : omp_get_max_threads();
  std::vector<EngineCounters> counters(n_blocks);
  std::exception_ptr failure;
#pragma omp parallel num_threads(threads)
  {
    Impl::Scratch scratch;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t k = 0; k < n_blocks; ++k) {
      try {
        Impl::Block b;
        b.first = k * m.config.block_size;
        b.rec = m.records.data() + b.first;
        b.tortoise = m.tortoises.data() + b.first;
        b.count = std::min(m.config.block_size, m.records.size() - b.first);
        m.load(b);
        m.advance(b, m.step, n_steps, scratch, counters[k], m.config.freeze_fixed_points);
        m.store(b);
      } catch (...) {
#pragma omp critical(poresift_percolation_failure)
        if (!failure) failure = std::current_exception();
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  m.step += n_steps;
  for (const EngineCounters& c : counters) {
    m.counters.fine_steps += c.fine_steps;
    m.counters.integrated_steps += c.integrated_steps;
    m.counters.frozen_steps += c.frozen_steps;
    m.counters.contact_steps += c.contact_steps;
    m.counters.pair_evaluations += c.pair_evaluations;
    m.counters.floor_evaluations += c.floor_evaluations;
    m.counters.rescans += c.rescans;
    m.counters.rescan_candidates += c.rescan_candidates;
    m.counters.fixed_points += c.fixed_points;
    m.counters.rested += c.rested;
  }
}

std::size_t FinesEngine::step_count() const noexcept { return impl_->step; }
double FinesEngine::time_s() const noexcept { return static_cast<double>(impl_->step) * impl_->config.dt_s; }
std::size_t FinesEngine::size() const noexcept { return impl_->records.size(); }
const EngineCounters& FinesEngine::counters() const noexcept { return impl_->counters; }
const EngineConfig& FinesEngine::config() const noexcept { return impl_->config; }
const BedIndex& FinesEngine::index() const noexcept { return impl_->index; }
double FinesEngine::reference_diameter_m() const noexcept { return impl_->reference_d; }
double FinesEngine::free_surface_z_m() const noexcept { return impl_->index.bed_top(); }
double FinesEngine::floor_z_m() const noexcept { return impl_->floor_z; }
const TimeStepReport& FinesEngine::time_step_report() const noexcept { return impl_->report; }

FineState FinesEngine::fine(std::size_t i) const {
  const Record& r = impl_->records[i];
  const Dynamics d = impl_->state_now(r);
  FineState s;
  s.position_m = d.x;
  s.velocity_m_s = d.v;
  s.angular_velocity_rad_s = d.w;
  s.radius_m = r.radius;
  s.status = static_cast<FineStatus>(r.status);
  s.contacts = d.n_slots + d.floor_touching;
  s.passes = r.passes;
  s.entry_step = r.entry_step;
  s.first_exit_step = r.first_exit_step;
  s.frozen_step = r.frozen_step;
  s.cycle = r.cycle;
  return s;
}

std::vector<FineState> FinesEngine::fines() const {
  std::vector<FineState> out(size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = fine(i);
  return out;
}

namespace {
constexpr char kMagic[8] = {'P', 'S', 'P', 'E', 'R', 'C', '0', '1'};
struct StateHeader {
  char magic[8];
  std::uint64_t record_size;
  std::uint64_t fines;
  std::uint64_t step;
  double dt_s;
  EngineCounters counters;
};

// A saved state's header, checked: the length it must have for its number of fines.
StateHeader state_header(std::span<const std::uint8_t> bytes) {
  StateHeader hdr{};
  if (bytes.size() < sizeof hdr) refuse("saved state: too short");
  std::memcpy(&hdr, bytes.data(), sizeof hdr);
  if (std::memcmp(hdr.magic, kMagic, sizeof kMagic) != 0) refuse("saved state: not a fines-engine state");
  if (hdr.record_size != sizeof(Record)) refuse("saved state: written by another build of poresift");
  if (bytes.size() != sizeof hdr + (sizeof(Record) + sizeof(Dynamics)) * hdr.fines) refuse("saved state: wrong length");
  return hdr;
}

}  // namespace

std::vector<std::uint8_t> FinesEngine::save_state() const {
  const Impl& m = *impl_;
  StateHeader hdr{};
  std::memcpy(hdr.magic, kMagic, sizeof kMagic);
  hdr.record_size = sizeof(Record);
  hdr.fines = m.records.size();
  hdr.step = m.step;
  hdr.dt_s = m.config.dt_s;
  hdr.counters = m.counters;
  const std::size_t rec_bytes = sizeof(Record) * m.records.size();
  std::vector<std::uint8_t> out(sizeof hdr + rec_bytes + sizeof(Dynamics) * m.tortoises.size());
  std::memcpy(out.data(), &hdr, sizeof hdr);
  std::memcpy(out.data() + sizeof hdr, m.records.data(), rec_bytes);
  std::memcpy(out.data() + sizeof hdr + rec_bytes, m.tortoises.data(), sizeof(Dynamics) * m.tortoises.size());
  return out;
}

void FinesEngine::load_state(std::span<const std::uint8_t> bytes) {
  Impl& m = *impl_;
  const StateHeader hdr = state_header(bytes);
  if (hdr.fines != m.records.size()) refuse("saved state: a different number of fines");
  if (hdr.dt_s != m.config.dt_s) refuse("saved state: a different time step");
  std::vector<Record> records(hdr.fines);
  std::memcpy(records.data(), bytes.data() + sizeof hdr, sizeof(Record) * hdr.fines);
  std::vector<Dynamics> tortoises(hdr.fines);
  std::memcpy(tortoises.data(), bytes.data() + sizeof hdr + sizeof(Record) * hdr.fines, sizeof(Dynamics) * hdr.fines);
  for (std::size_t i = 0; i < records.size(); ++i)
    if (records[i].radius != m.records[i].radius) refuse("saved state: fine " + std::to_string(i) + " has another radius");
  m.records = std::move(records);
  m.tortoises = std::move(tortoises);
  m.step = hdr.step;
  m.counters = hdr.counters;
}

// A state is the header, every fine's Record, then every fine's tortoise: a population's is its
// shares' records one after the other, then their tortoises likewise.
std::vector<std::uint8_t> FinesEngine::join_states(std::span<const std::vector<std::uint8_t>> shares) {
  if (shares.empty()) refuse("join_states: no shares");
  StateHeader whole = state_header(shares.front());
  whole.fines = 0;
  whole.counters = {};
  for (const auto& share : shares) {
    const StateHeader h = state_header(share);
    if (h.step != state_header(shares.front()).step || h.dt_s != whole.dt_s)
      refuse("join_states: the shares are of different steps or time steps");
    whole.fines += h.fines;
    whole.counters += h.counters;
  }
  std::vector<std::uint8_t> out(sizeof whole + (sizeof(Record) + sizeof(Dynamics)) * whole.fines);
  std::memcpy(out.data(), &whole, sizeof whole);
  std::uint8_t* records = out.data() + sizeof whole;
  std::uint8_t* tortoises = records + sizeof(Record) * whole.fines;
  for (const auto& share : shares) {
    const std::size_t n = state_header(share).fines;
    std::memcpy(records, share.data() + sizeof whole, sizeof(Record) * n);
    std::memcpy(tortoises, share.data() + sizeof whole + sizeof(Record) * n, sizeof(Dynamics) * n);
    records += sizeof(Record) * n;
    tortoises += sizeof(Dynamics) * n;
  }
  return out;
}

std::vector<std::uint8_t> FinesEngine::share_of_state(std::span<const std::uint8_t> whole, std::size_t first,
                                                      std::size_t count) {
  StateHeader h = state_header(whole);
  if (first + count > h.fines || count == 0) refuse("share_of_state: the share is not within the saved fines");
  const std::size_t n = h.fines;
  h.fines = count;
  if (first != 0) h.counters = {};
  std::vector<std::uint8_t> out(sizeof h + (sizeof(Record) + sizeof(Dynamics)) * count);
  std::memcpy(out.data(), &h, sizeof h);
  std::memcpy(out.data() + sizeof h, whole.data() + sizeof h + sizeof(Record) * first, sizeof(Record) * count);
  std::memcpy(out.data() + sizeof h + sizeof(Record) * count,
              whole.data() + sizeof h + sizeof(Record) * n + sizeof(Dynamics) * first, sizeof(Dynamics) * count);
  return out;
}

double contact_law_seconds_per_evaluation(const EngineConfig& config, double bed_radius_m, double fine_radius_m,
                                          std::size_t batch, std::size_t repetitions) {
  if (batch == 0 || repetitions == 0) refuse("contact_law_seconds_per_evaluation: batch and repetitions must be > 0");
  if (!(bed_radius_m > 0.0) || !(fine_radius_m > 0.0)) refuse("contact_law_seconds_per_evaluation: radii must be > 0");
  simd::Isa v = simd::Isa::baseline;
  try {
    v = simd::resolve(config.vectorization);
  } catch (const std::invalid_argument& e) {
    refuse(e.what());
  }
  contact::PairTables table;
  const Kernels k = std::visit(
      [&](const auto& q) {
        using Law = contact::law_of<std::decay_t<decltype(q)>>;
        const contact::LawOptions o{config.coulomb_limit, config.limit_force, config.tangential_damping};
        contact::ContactLaws::Table<Law> t;
        t.pairs = {Law::make_pair(config.bed_material, config.fine_material, q, o)};
        const Kernels picked = pick_kernels<Law>(v, config.scheme, config.coulomb_limit, config.limit_force,
                                                 contact::rolling_of(t.pairs[0].rolling_friction));
        table = std::move(t);
        return picked;
      },
      config.law);
  const void* law = std::visit([](const auto& t) -> const void* { return t.pairs.data(); }, table);
  const double m = dem::sphere_mass(fine_radius_m, config.fine_material.density_kg_m3);
  Batch b;
  b.reserve(batch);
  std::uint64_t h = 12345;
  auto u = [&h] { return unit(h = splitmix64(h)); };  // in [0, 1)
  for (std::size_t c = 0; c < batch; ++c) {
    // A random direction from the bed sphere's centre to the fine's, at an overlap in [1e-4, 1e-3] r_f.
    const double cz = 2.0 * u() - 1.0, phi = 6.283185307179586 * u(), sz = std::sqrt(1.0 - cz * cz);
    const double dist = bed_radius_m + fine_radius_m * (1.0 - 1e-4 - 9e-4 * u());
    b.a(Batch::DX)[c] = dist * sz * std::cos(phi);
    b.a(Batch::DY)[c] = dist * sz * std::sin(phi);
    b.a(Batch::DZ)[c] = dist * cz;
    for (std::size_t a : {Batch::VX, Batch::VY, Batch::VZ}) b.a(a)[c] = 0.2 * u() - 0.1;
    for (std::size_t a : {Batch::WX, Batch::WY, Batch::WZ}) b.a(a)[c] = (0.2 * u() - 0.1) / fine_radius_m;
    b.a(Batch::RI)[c] = bed_radius_m;
    b.a(Batch::RJ)[c] = fine_radius_m;
    b.a(Batch::RS)[c] = contact::effective_radius(bed_radius_m, fine_radius_m);
    b.a(Batch::MS)[c] = contact::effective_mass(std::numeric_limits<double>::infinity(), m);
    for (std::size_t a : {Batch::HX, Batch::HY, Batch::HZ}) b.a(a)[c] = 0.0;
  }
  k.law(b, batch, law, config.dt_s);  // warm up (and the histories become those of a contact)
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t r = 0; r < repetitions; ++r) k.law(b, batch, law, config.dt_s);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double sink = 0.0;  // the results are used, so the loop cannot be dropped
  for (std::size_t c = 0; c < batch; ++c) sink += b.a(Batch::FZ)[c];
  if (!std::isfinite(sink)) refuse("contact_law_seconds_per_evaluation: the law gave non-finite forces");
  return s / static_cast<double>(batch * repetitions);
}

Vec3 release_point(const bed::Box& box, const ReleaseLayer& layer, std::size_t fine, std::uint64_t draw,
                   double radius_m) noexcept {
  std::uint64_t h = splitmix64(layer.seed);
  h = splitmix64(h ^ static_cast<std::uint64_t>(fine));
  h = splitmix64(h ^ (draw * 0xd1b54a32d192ed03ULL));
  const double u1 = unit(h = splitmix64(h));
  const double u2 = unit(h = splitmix64(h));
  const double u3 = unit(splitmix64(h));
  Vec3 p;
  p.x = box.lo.x + box.length(0) * u1;
  p.y = box.lo.y + box.length(1) * u2;
  if (p.x >= box.hi.x) p.x = box.lo.x;
  if (p.y >= box.hi.y) p.y = box.lo.y;
  const double lo = layer.z_lo_m + radius_m, hi = layer.z_hi_m - radius_m;
  p.z = hi > lo ? lo + (hi - lo) * u3 : 0.5 * (layer.z_lo_m + layer.z_hi_m);
  return p;
}

std::vector<Fine> release_fines(const bed::Box& box, const ReleaseLayer& layer, std::span<const double> radii_m) {
  std::vector<Fine> out(radii_m.size());
  for (std::size_t i = 0; i < radii_m.size(); ++i) {
    out[i].radius_m = radii_m[i];
    out[i].position_m = release_point(box, layer, i, 0, radii_m[i]);
  }
  return out;
}

}  // namespace poresift::percolation
