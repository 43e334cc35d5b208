#include "poresift/packing/fire.hpp"

#include <cmath>


namespace poresift::packing {

namespace {

// v <- (1 - alpha) v + alpha |v| F / |F| over one set of vectors.
void mix(std::span<Vec3> v, std::span<const Vec3> f, double alpha) noexcept {
  double v2 = 0.0, f2 = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    v2 += norm2(v[i]);
    f2 += norm2(f[i]);
  }
  if (!(f2 > 0.0)) return;
  const double steer = alpha * std::sqrt(v2 / f2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = (1.0 - alpha) * v[i] + steer * f[i];
}

}  // namespace

double fire_mix(std::span<Vec3> v, std::span<const Vec3> f, std::span<Vec3> w, std::span<const Vec3> t,
                const FireOptions& o, FireState& s) noexcept {
  const bool rot = o.rotations && !w.empty() && w.size() == t.size();
  double power = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) power += dot(f[i], v[i]);
  if (rot)
    for (std::size_t i = 0; i < w.size(); ++i) power += dot(t[i], w[i]);
  if (power > 0.0) {
    mix(v, f, s.alpha);
    if (rot) mix(w, t, s.alpha);
    if (++s.positive_steps > o.delay_steps) s.alpha *= o.alpha_decay;
  } else {
    for (Vec3& x : v) x = Vec3{};
    if (rot)
      for (Vec3& x : w) x = Vec3{};
    s.alpha = o.alpha_start;
    s.positive_steps = 0;
    ++s.quenches;
  }
  return power;
}

double fire_update(dem::Simulation& sim, const FireOptions& options, FireState& state) {
  const dem::Simulation::UnorderedKinematics k = sim.unordered_kinematics();
  return fire_mix(k.velocity_m_s, k.force_n, k.angular_velocity_rad_s, k.torque_n_m, options, state);
}

}  // namespace poresift::packing
