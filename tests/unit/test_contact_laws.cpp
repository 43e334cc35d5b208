// The contact laws as pure functions: parameter derivation against hand-computed values, the
// geometry conventions, no attraction, the Coulomb limit and the rescaled history, i <-> j
// symmetry, frozen partners and walls, the two tangential-history schemes, rolling resistance.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/contact/hertz_mindlin.hpp"
#include "poresift/contact/linear.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/rolling.hpp"
#include "poresift/contact/tangential_history.hpp"

using namespace poresift;
using namespace poresift::contact;

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// The paper's fines/bed material (Vyas et al. Sec. 2.2): E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5.
Material paper_material() { return Material{5e7, 0.4, 0.8, 0.5, 2500.0}; }

double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

SphereState sphere(Vec3 x, double r, Vec3 v = {}, Vec3 w = {}, double rho = 2500.0) {
  return SphereState{x, v, w, r, sphere_mass(r, rho)};
}

Vec3 random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Vec3{u(rng), u(rng), u(rng)} * scale;
}

Vec3 unit(const Vec3& v) { return v * (1.0 / norm(v)); }

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

}  // namespace

// ---------------------------------------------------------------- materials

TEST(ContactMaterial, LegalMaterialHasNoProblem) {
  EXPECT_EQ(validate_material(paper_material()), "");
  Material rigid = paper_material();
  rigid.youngs_modulus_pa = inf;  // an undeformable wall
  EXPECT_EQ(validate_material(rigid), "");
  Material negative_nu = paper_material();
  negative_nu.poisson_ratio = -0.5;  // auxetic: legal
  EXPECT_EQ(validate_material(negative_nu), "");
}

TEST(ContactMaterial, EachIllegalValueIsNamed) {
  auto problem_with = [](auto change) {
    Material m = paper_material();
    change(m);
    return validate_material(m);
  };
  EXPECT_NE(problem_with([](Material& m) { m.youngs_modulus_pa = 0.0; }).find("Young's modulus"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.youngs_modulus_pa = -1e9; }).find("got -1e+09"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.poisson_ratio = 0.5; }).find("Poisson"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.poisson_ratio = -1.0; }).find("Poisson"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.restitution = 0.0; }).find("restitution"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.restitution = 1.01; }).find("restitution"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.friction = -0.1; }).find("friction"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.density_kg_m3 = 0.0; }).find("density"), std::string::npos);
  EXPECT_NE(problem_with([](Material& m) { m.rolling_friction = -1e-3; }).find("rolling"), std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(problem_with([&](Material& m) { m.youngs_modulus_pa = nan; }), "");
  EXPECT_NE(problem_with([&](Material& m) { m.poisson_ratio = nan; }), "");
  EXPECT_NE(problem_with([&](Material& m) { m.restitution = nan; }), "");
  EXPECT_NE(problem_with([&](Material& m) { m.friction = inf; }), "");
}

TEST(ContactMaterial, RestitutionBetaAndPairMixing) {
  // beta = ln e / sqrt(ln^2 e + pi^2); e = 0.8: ln 0.8 = -0.2231435513, -> -0.0708503002.
  EXPECT_NEAR(restitution_beta(0.8), -0.07085030019536805, 1e-15);
  EXPECT_EQ(restitution_beta(1.0), 0.0);
  EXPECT_LT(restitution_beta(0.05), -0.69);  // ln 0.05 = -3.0; -3/sqrt(9 + 9.87) = -0.690
  EXPECT_EQ(mix_pair_coefficient(0.5, 0.5), 0.5);
  EXPECT_DOUBLE_EQ(mix_pair_coefficient(0.2, 0.8), 0.4);
}

// ---------------------------------------------------------------- parameters

TEST(ContactHertzMindlin, EffectiveModuliOfThePaperMaterial) {
  const Material m = paper_material();
  const HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  // E* = E / (2 (1 - nu^2)) = 5e7 / 1.68; G* = E / (4 (2 - nu)(1 + nu)) = 5e7 / 8.96.
  EXPECT_NEAR(p.effective_modulus_pa, 29761904.76190476, 1e-6);
  EXPECT_NEAR(p.effective_shear_modulus_pa, 5580357.142857144, 1e-6);
  EXPECT_DOUBLE_EQ(p.effective_modulus_pa, effective_modulus(elastic(m), elastic(m)));  // hertz.hpp
  EXPECT_DOUBLE_EQ(p.beta, restitution_beta(0.8));
  EXPECT_EQ(p.friction, 0.5);
  EXPECT_EQ(p.rolling_friction, 0.0);
}

TEST(ContactHertzMindlin, ShearModulusOfTwoMaterialsAddsCompliances) {
  const ElasticMaterial glass{7e10, 0.22}, steel{2e11, 0.30};
  const double expected = 1.0 / (2 * (2 - 0.22) * (1 + 0.22) / 7e10 + 2 * (2 - 0.30) * (1 + 0.30) / 2e11);
  EXPECT_NEAR(effective_shear_modulus(glass, steel), expected, 1e-12 * expected);
  const ElasticMaterial rigid{inf, 0.0};
  EXPECT_DOUBLE_EQ(effective_shear_modulus(glass, rigid), 7e10 / (2 * (2 - 0.22) * (1 + 0.22)));
}

TEST(ContactHertzMindlin, StiffnessesAndDampingAgainstHandValues) {
  // Two 1 mm spheres of the paper material, delta = 1 um: r* = 0.5 mm, m* = m/2,
  // s = sqrt(r* delta) = 2.2360680e-5 m; k_n = 4/3 E* s = 887.32856 N/m; k_t = 8 G* s = 998.24463 N/m;
  // gamma_n = -2 sqrt(5/6) beta sqrt(2 E* s m*) = 0.0107986195; gamma_t = -2 sqrt(5/6) beta sqrt(8 G* s m*) = 0.0093518788.
  const Material m = paper_material();
  const HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3), sphere({2e-3 - 1e-6, 0, 0}, 1e-3));
  ASSERT_NEAR(g.overlap_m, 1e-6, 1e-18);
  EXPECT_NEAR(g.effective_radius_m, 5e-4, 1e-18);
  EXPECT_NEAR(g.effective_mass_kg, 1.0471975511965977e-05 / 2, 1e-20);
  const ContactCoefficients c = hertz_mindlin_coefficients(p, g);
  EXPECT_NEAR(c.normal_stiffness_n_m, 887.3285624999165, 1e-9);
  EXPECT_NEAR(c.tangential_stiffness_n_m, 998.2446328124063, 1e-9);
  EXPECT_NEAR(c.normal_damping_n_s_m, 0.010798619501918301, 1e-15);
  EXPECT_NEAR(c.tangential_damping_n_s_m, 0.00935187881446331, 1e-15);

  HertzMindlinPair no_tangential_damping = p;
  no_tangential_damping.tangential_damping = false;
  EXPECT_EQ(hertz_mindlin_coefficients(no_tangential_damping, g).tangential_damping_n_s_m, 0.0);
}

TEST(ContactHertzMindlin, ElasticNormalForceIsHertzForce) {
  const Material m = paper_material();
  HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  for (double delta : {1e-9, 1e-7, 1e-5, 1e-4}) {
    const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3), sphere({1.5e-3 - delta, 0, 0}, 5e-4));
    Vec3 xi{};
    const ContactForces f = hertz_mindlin_force(p, g, xi);
    const double expected = hertz_force(p.effective_modulus_pa, g.effective_radius_m, g.overlap_m);
    EXPECT_NEAR(f.normal_force_n, expected, 1e-12 * expected) << delta;
    expect_vec_near(f.force_on_i_n, Vec3{-expected, 0, 0}, 1e-12 * expected);
  }
}

TEST(ContactLinear, ParametersFromRestitution) {
  const Material m = paper_material();
  const LinearPair p = make_linear_pair(m, m, 1e12);
  EXPECT_EQ(p.normal_stiffness_n_m, 1e12);
  EXPECT_DOUBLE_EQ(p.tangential_stiffness_n_m, 2.0 / 7.0 * 1e12);
  const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3), sphere({2e-3 - 1e-9, 0, 0}, 1e-3));
  const ContactCoefficients c = linear_coefficients(p, g);
  // gamma_n = -2 beta sqrt(k_n m*) = 2 * 0.0708503 * sqrt(1e12 * 5.2359878e-6) = 324.23...
  EXPECT_NEAR(c.normal_damping_n_s_m, 2 * 0.07085030019536805 * std::sqrt(1e12 * 1.0471975511965977e-05 / 2), 1e-9);
  EXPECT_EQ(c.tangential_damping_n_s_m, c.normal_damping_n_s_m);  // LIGGGHTS hooke: gamma_t = gamma_n
  EXPECT_EQ(make_linear_pair(m, m, 1e6, 3e5).tangential_stiffness_n_m, 3e5);
}

// ---------------------------------------------------------------- geometry

TEST(ContactGeometry, NormalOverlapAndContactPointVelocity) {
  // i at the origin spinning about z, j at +x; i's surface point at arm c_i along +x moves with
  // w x (c_i n) = w c_i (+y).
  const double r = 1e-3, delta = 2e-5, w = 100.0;
  const SphereState i = sphere({0, 0, 0}, r, {0, 0, 0}, {0, 0, w});
  const SphereState j = sphere({2 * r - delta, 0, 0}, r);
  const ContactGeometry g = sphere_sphere_geometry(i, j);
  expect_vec_near(g.normal, {1, 0, 0}, 1e-15);
  EXPECT_NEAR(g.overlap_m, delta, 1e-18);
  EXPECT_NEAR(g.contact_arm_i_m, r - delta / 2, 1e-18);
  expect_vec_near(g.relative_velocity_m_s, {0, w * (r - delta / 2), 0}, 1e-15);
  EXPECT_NEAR(g.normal_velocity_m_s, 0.0, 1e-18);
  expect_vec_near(g.tangential_velocity_m_s, {0, w * (r - delta / 2), 0}, 1e-15);

  // j spinning the same way: its surface point (at -c_j n from j) moves with w x (-c_j n) = -w c_j y,
  // so the relative velocity doubles.
  const SphereState j_spin = sphere({2 * r - delta, 0, 0}, r, {0, 0, 0}, {0, 0, w});
  expect_vec_near(sphere_sphere_geometry(i, j_spin).tangential_velocity_m_s, {0, 2 * w * (r - delta / 2), 0}, 1e-15);

  // Approach: v_n = d(delta)/dt > 0.
  const SphereState i_moving = sphere({0, 0, 0}, r, {0.3, 0.1, 0});
  const ContactGeometry ga = sphere_sphere_geometry(i_moving, j);
  EXPECT_DOUBLE_EQ(ga.normal_velocity_m_s, 0.3);
  expect_vec_near(ga.tangential_velocity_m_s, {0, 0.1, 0}, 1e-15);
}

TEST(ContactGeometry, FrozenPartnerAndWallUseTheFreeMass) {
  const double r = 1e-3;
  const SphereState i = sphere({0, 0, 0}, r);
  SphereState j = sphere({2 * r - 1e-6, 0, 0}, r);
  EXPECT_DOUBLE_EQ(sphere_sphere_geometry(i, j).effective_mass_kg, i.mass_kg / 2);
  j.mass_kg = inf;  // frozen
  EXPECT_DOUBLE_EQ(sphere_sphere_geometry(i, j).effective_mass_kg, i.mass_kg);
  EXPECT_DOUBLE_EQ(sphere_sphere_geometry(j, i).effective_mass_kg, i.mass_kg);
  EXPECT_EQ(effective_mass(inf, inf), inf);

  // A wall at z = 0 with its normal +z, the sphere's centre at z = r - delta, the wall moving in +x.
  const double delta = 3e-6;
  const PlaneWall wall{{5, 5, 0}, {0, 0, 1}, {0.2, 0, 0}};
  const SphereState s = sphere({0, 0, r - delta}, r, {0, 0, -0.5}, {0, 10.0, 0});
  const ContactGeometry g = sphere_wall_geometry(s, wall);
  expect_vec_near(g.normal, {0, 0, -1}, 0.0);
  EXPECT_NEAR(g.overlap_m, delta, 1e-18);
  EXPECT_EQ(g.effective_radius_m, r);
  EXPECT_EQ(g.effective_mass_kg, s.mass_kg);
  EXPECT_DOUBLE_EQ(g.normal_velocity_m_s, 0.5);
  // Contact-point velocity: v - v_wall + w x (c n) = (-0.2, 0, -0.5) + (0,10,0) x (0,0,-c) = (-0.2 - 10 c, 0, -0.5).
  const double c = r - delta / 2;
  expect_vec_near(g.tangential_velocity_m_s, {-0.2 - 10.0 * c, 0, 0}, 1e-15);
  EXPECT_FALSE(sphere_wall_geometry(sphere({0, 0, 2 * r}, r), wall).touching());
}

TEST(ContactGeometry, SynchronizedSplitsTheVelocityAgainstTheHalfStepNormal) {
  const double r = 1e-3, dt = 1e-3;
  const SphereState i = sphere({0, 0, 0}, r, {0, 0.5, 0});
  const SphereState j = sphere({2 * r - 1e-5, 0, 0}, r);
  const ContactGeometry g = sphere_sphere_geometry(i, j, TangentialScheme::synchronized, dt);
  // Half a step back i was at y = -0.5 dt/2: n_half = unit(x_j - x_i + (dt/2)(v_i - v_j)).
  const Vec3 n_half = unit(Vec3{2 * r - 1e-5, 0.5 * dt / 2, 0});
  expect_vec_near(g.velocity_normal, n_half, 1e-15);
  expect_vec_near(g.normal, {1, 0, 0}, 1e-15);
  EXPECT_NEAR(g.normal_velocity_m_s, 0.5 * n_half.y, 1e-15);
  EXPECT_NEAR(dot(g.tangential_velocity_m_s, n_half), 0.0, 1e-15);
  // The damping velocity is turned into the full-step plane, keeping its magnitude.
  const Vec3 v = tangential_velocity_in_force_plane(g);
  EXPECT_NEAR(dot(v, g.normal), 0.0, 1e-15);
  EXPECT_NEAR(norm(v), norm(g.tangential_velocity_m_s), 1e-15);
}

// ---------------------------------------------------------------- normal force

TEST(ContactHertzMindlin, NeverAttractive) {
  // Separating fast at a small overlap: k_n delta + gamma_n v_n < 0, clamped to 0.
  const Material m = paper_material();
  const HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const ContactGeometry g =
      sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3, {-5.0, 0, 0}), sphere({2e-3 - 1e-10, 0, 0}, 1e-3, {5.0, 0, 0}));
  ASSERT_LT(hertz_mindlin_coefficients(p, g).normal_stiffness_n_m * g.overlap_m +
                hertz_mindlin_coefficients(p, g).normal_damping_n_s_m * g.normal_velocity_m_s,
            0.0);
  Vec3 xi{1e-9, 0, 0};  // also along n: irrelevant; a history with F_n = 0 cannot hold force
  const ContactForces f = hertz_mindlin_force(p, g, xi);
  EXPECT_EQ(f.normal_force_n, 0.0);
  expect_vec_near(f.force_on_i_n, {0, 0, 0}, 0.0);
  EXPECT_EQ(norm(xi), 0.0);

  const LinearPair lp = make_linear_pair(m, m, 1e6);
  Vec3 xi2{};
  EXPECT_EQ(linear_force(lp, g, xi2).normal_force_n, 0.0);

  // limit_force = false is LIGGGHTS's default (limitForce off): the dashpot then pulls.
  HertzMindlinPair pulls = p;
  pulls.limit_force = false;
  Vec3 xi3{};
  const ContactForces fa = hertz_mindlin_force(pulls, g, xi3);
  EXPECT_LT(fa.normal_force_n, 0.0);
  EXPECT_GT(dot(fa.force_on_i_n, g.normal), 0.0);

  // Over many random states the normal part of the force on i never points towards j.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const SphereState a = sphere({0, 0, 0}, 1e-3, random_vec(rng, 3.0), random_vec(rng, 1e3));
    const Vec3 dir = unit(random_vec(rng, 1.0));
    const SphereState b = sphere(dir * (2e-3 - 1e-5 * u(rng)), 1e-3, random_vec(rng, 3.0), random_vec(rng, 1e3));
    const ContactGeometry gg = sphere_sphere_geometry(a, b);
    Vec3 h = random_vec(rng, 1e-7);
    h -= dot(h, gg.normal) * gg.normal;
    const ContactForces ff = hertz_mindlin_force(p, gg, h);
    EXPECT_GE(ff.normal_force_n, 0.0);
    EXPECT_LE(dot(ff.force_on_i_n, gg.normal), 1e-12 * (1.0 + norm(ff.force_on_i_n)));
  }
}

TEST(ContactHertzMindlin, NoContactNoForceAndHistoryForgotten) {
  const Material m = paper_material();
  const HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3), sphere({2.001e-3, 0, 0}, 1e-3));
  Vec3 xi{0, 1e-7, 0};
  const ContactForces f = hertz_mindlin_force(p, g, xi);
  EXPECT_EQ(f.normal_force_n, 0.0);
  EXPECT_EQ(norm(f.force_on_i_n), 0.0);
  EXPECT_EQ(norm(xi), 0.0);
}

// ---------------------------------------------------------------- tangential force

TEST(ContactTangential, CoulombLimitHoldsAndHistoryIsRescaledOnSlip) {
  const Material m = paper_material();
  HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, 1e-3, {0, 0.01, 0}), sphere({2e-3 - 1e-6, 0, 0}, 1e-3));
  const ContactCoefficients c = hertz_mindlin_coefficients(p, g);
  for (CoulombLimit limit : {CoulombLimit::spring_only, CoulombLimit::total_force}) {
    p.coulomb_limit = limit;
    const Vec3 xi0{0, 1e-5, 2e-5};  // a spring force far above mu F_n
    Vec3 xi = xi0;
    const ContactForces f = hertz_mindlin_force(p, g, xi);
    EXPECT_TRUE(f.sliding);
    EXPECT_NEAR(norm(f.tangential_force_on_i_n), p.friction * f.normal_force_n, 1e-12 * f.normal_force_n);
    if (limit == CoulombLimit::spring_only) {
      // LIGGGHTS: the spring alone carries mu F_n, xi = -F_t / k_t, parallel to the old xi.
      expect_vec_near(xi, f.tangential_force_on_i_n * (-1.0 / c.tangential_stiffness_n_m), 1e-20);
      EXPECT_NEAR(norm(xi), p.friction * f.normal_force_n / c.tangential_stiffness_n_m, 1e-18);
      EXPECT_NEAR(dot(unit(xi), unit(xi0)), 1.0, 1e-14);
    } else {
      // LAMMPS: xi is the elastic part of the limited force, xi = -(F_t + gamma_t v_t)/k_t.
      const Vec3 expected = (f.tangential_force_on_i_n + c.tangential_damping_n_s_m * g.tangential_velocity_m_s) *
                            (-1.0 / c.tangential_stiffness_n_m);
      expect_vec_near(xi, expected, 1e-20);
    }
  }
}

TEST(ContactTangential, StickingSpringIsUnchangedAndDampingAdds) {
  const Vec3 v_t{0, 0.02, 0};
  Vec3 xi{0, 1e-9, 0};
  const TangentialForce t = tangential_force(1000.0, 0.01, 0.5, 1.0, v_t, xi, CoulombLimit::spring_only);
  EXPECT_FALSE(t.sliding);
  expect_vec_near(t.force_on_i_n, {0, -1000.0 * 1e-9 - 0.01 * 0.02, 0}, 1e-18);
  expect_vec_near(xi, {0, 1e-9, 0}, 0.0);
}

TEST(ContactTangential, LiggghtsLimitsOnlyTheSpring) {
  // What LIGGGHTS 3.8 does and LAMMPS does not: a sticking spring below mu F_n plus an unlimited
  // dashpot can exceed mu F_n. Spring 0.4 N, dashpot 0.3 N, limit 0.5 N.
  const Vec3 v_t{0, 30.0, 0};
  Vec3 xi_l{0, 4e-4, 0}, xi_t = xi_l;
  const TangentialForce liggghts = tangential_force(1000.0, 0.01, 0.5, 1.0, v_t, xi_l, CoulombLimit::spring_only);
  EXPECT_FALSE(liggghts.sliding);
  EXPECT_NEAR(norm(liggghts.force_on_i_n), 0.7, 1e-12);
  const TangentialForce lammps = tangential_force(1000.0, 0.01, 0.5, 1.0, v_t, xi_t, CoulombLimit::total_force);
  EXPECT_TRUE(lammps.sliding);
  EXPECT_NEAR(norm(lammps.force_on_i_n), 0.5, 1e-12);
  // elastic part: -k xi = F_t + gamma v = -0.5 + 0.3 = -0.2 N
  EXPECT_NEAR(xi_t.y, 2e-4, 1e-15);
}

TEST(ContactTangential, TotalForceLimitHoldsForRandomStates) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    Vec3 xi = random_vec(rng, 1e-6);
    const double fn = u(rng), mu = u(rng), kt = 1e3 * u(rng), gt = 0.1 * u(rng);
    const TangentialForce t = tangential_force(kt, gt, mu, fn, random_vec(rng, 5.0), xi, CoulombLimit::total_force);
    EXPECT_LE(norm(t.force_on_i_n), mu * fn * (1 + 1e-12));
  }
}

TEST(ContactTangential, ZeroFrictionOrZeroNormalForceCarriesNothing) {
  Vec3 xi{0, 1e-6, 0};
  EXPECT_EQ(norm(tangential_force(1e3, 0.01, 0.0, 1.0, {0, 1, 0}, xi, CoulombLimit::spring_only).force_on_i_n), 0.0);
  EXPECT_EQ(norm(xi), 0.0);
  Vec3 xi2{0, 1e-6, 0};
  EXPECT_EQ(norm(tangential_force(1e3, 0.01, 0.5, 0.0, {0, 1, 0}, xi2, CoulombLimit::total_force).force_on_i_n), 0.0);
}

// ---------------------------------------------------------------- symmetry

TEST(ContactHertzMindlin, SwappingIAndJFlipsTheForceAndKeepsTheTorques) {
  Material m = paper_material();
  m.rolling_friction = 0.05;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (CoulombLimit limit : {CoulombLimit::spring_only, CoulombLimit::total_force}) {
    const HertzMindlinPair p = make_hertz_mindlin_pair(m, m, limit);
    for (int k = 0; k < 500; ++k) {
      const double ri = 1e-3 * (0.5 + u(rng)), rj = 1e-3 * (0.5 + u(rng));
      const Vec3 dir = unit(random_vec(rng, 1.0));
      const SphereState a = sphere(random_vec(rng, 1e-2), ri, random_vec(rng, 1.0), random_vec(rng, 1e3));
      const SphereState b = sphere(a.position_m + dir * (ri + rj - 1e-5 * u(rng)), rj, random_vec(rng, 1.0),
                                   random_vec(rng, 1e3));
      const ContactGeometry gab = sphere_sphere_geometry(a, b);
      const ContactGeometry gba = sphere_sphere_geometry(b, a);
      Vec3 xi_ab = random_vec(rng, 1e-7);
      xi_ab -= dot(xi_ab, gab.normal) * gab.normal;
      Vec3 xi_ba = -xi_ab;  // the same spring, seen from the other sphere
      const ContactForces fab = hertz_mindlin_force(p, gab, xi_ab);
      const ContactForces fba = hertz_mindlin_force(p, gba, xi_ba);
      const double scale = 1e-12 * (norm(fab.force_on_i_n) + 1e-12);
      expect_vec_near(fba.force_on_i_n, -fab.force_on_i_n, scale);
      expect_vec_near(fba.torque_on_i_n_m, fab.torque_on_j_n_m, scale * 1e-2);
      expect_vec_near(fba.torque_on_j_n_m, fab.torque_on_i_n_m, scale * 1e-2);
      expect_vec_near(xi_ba, -xi_ab, 1e-22);
      EXPECT_EQ(fab.sliding, fba.sliding);
    }
  }
}

TEST(ContactHertzMindlin, TangentialForceTorquesBothSpheresAboutTheContactPoint) {
  const Material m = paper_material();
  HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const double ri = 1e-3, rj = 5e-4, delta = 2e-6;
  const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, ri), sphere({ri + rj - delta, 0, 0}, rj));
  Vec3 xi{0, 1e-9, 0};  // sticking: F_t = -k_t xi along -y
  const ContactForces f = hertz_mindlin_force(p, g, xi);
  ASSERT_FALSE(f.sliding);
  const double ft = -hertz_mindlin_coefficients(p, g).tangential_stiffness_n_m * 1e-9;
  expect_vec_near(f.tangential_force_on_i_n, {0, ft, 0}, 1e-18);
  // (c n) x F_t with n = +x, F_t along y: torque along z.
  expect_vec_near(f.torque_on_i_n_m, {0, 0, (ri - delta / 2) * ft}, 1e-20);
  expect_vec_near(f.torque_on_j_n_m, {0, 0, (rj - delta / 2) * ft}, 1e-20);
}

// ---------------------------------------------------------------- tangential history schemes

TEST(ContactTangentialHistory, RotationKeepsMagnitudeAndEndsInThePlane) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 1000; ++k) {
    Vec3 v = random_vec(rng, 1e-6);
    const Vec3 n = unit(random_vec(rng, 1.0));
    const double before = norm(v);
    rotate_into_plane(v, n);
    // One projection leaves a rounding residue ~ eps |v . n|; 1e-14 |v| bounds it.
    EXPECT_NEAR(norm(v), before, 1e-14 * before);
    EXPECT_NEAR(dot(v, n), 0.0, 1e-14 * before);
  }
  Vec3 along{0, 0, 2.0};
  rotate_into_plane(along, {0, 0, 1});
  EXPECT_EQ(norm(along), 0.0);  // no direction left in the plane (LAMMPS: scale 0)
}

TEST(ContactTangentialHistory, SynchronizedTurnsTheHistoryKeepingItsMagnitude) {
  // A history in the plane of n_half = x, the normal turned by 0.1 rad about z by t + dt, no slip.
  const double theta = 0.1;
  const Vec3 n_half{1, 0, 0}, n_full{std::cos(theta), std::sin(theta), 0};
  Vec3 xi{0, 1e-6, 0};
  update_tangential_history(xi, {}, 1e-5, n_half, n_full, TangentialScheme::synchronized);
  EXPECT_NEAR(norm(xi), 1e-6, 1e-21);
  EXPECT_NEAR(dot(xi, n_full), 0.0, 1e-21);
  // Standard (LIGGGHTS) projects: the turned history keeps cos(theta) of its length.
  Vec3 xs{0, 1e-6, 0};
  update_tangential_history(xs, {}, 1e-5, n_half, n_full, TangentialScheme::standard);
  EXPECT_NEAR(norm(xs), 1e-6 * std::cos(theta), 1e-21);
  EXPECT_NEAR(dot(xs, n_full), 0.0, 1e-21);
}

TEST(ContactTangentialHistory, SynchronizedIncrementsInTheHalfStepPlane) {
  // From zero: xi = rotate_into_plane(v_t dt, n_full), with v_t in the n_half plane.
  const Vec3 n_half = unit(Vec3{1, 0.05, 0}), n_full{1, 0, 0};
  Vec3 v_t{0.0, 0.0, 0.3};
  v_t -= dot(v_t, n_half) * n_half;
  Vec3 xi{};
  update_tangential_history(xi, v_t, 1e-5, n_half, n_full, TangentialScheme::synchronized);
  EXPECT_NEAR(norm(xi), 0.3 * 1e-5, 1e-20);
  EXPECT_NEAR(dot(xi, n_full), 0.0, 1e-20);
}

TEST(ContactTangentialHistory, BothSchemesAgreeWhenTheNormalDoesNotTurn) {
  std::mt19937_64 rng(9);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 n = unit(random_vec(rng, 1.0));
    Vec3 xi = random_vec(rng, 1e-6), v_t = random_vec(rng, 1.0);
    xi -= dot(xi, n) * n;
    v_t -= dot(v_t, n) * n;
    Vec3 a = xi, b = xi;
    update_tangential_history(a, v_t, 1e-6, n, n, TangentialScheme::standard);
    update_tangential_history(b, v_t, 1e-6, n, n, TangentialScheme::synchronized);
    expect_vec_near(a, b, 1e-20);
    expect_vec_near(a, xi + 1e-6 * v_t, 1e-20);
  }
}

// ---------------------------------------------------------------- rolling resistance

TEST(ContactRolling, ConstantTorqueOpposesTheRelativeSpin) {
  const Vec3 n{0, 0, 1};
  const double mu_r = 0.1, r_eff = 5e-4, fn = 2.0;
  const Vec3 m = rolling_resistance_torque(mu_r, r_eff, fn, {3.0, 0, 0}, n);
  expect_vec_near(m, {-mu_r * r_eff * fn, 0, 0}, 1e-18);
  // Magnitude independent of the spin rate; the twisting part (along n) removed.
  const Vec3 m2 = rolling_resistance_torque(mu_r, r_eff, fn, {300.0, 0, 400.0}, n);
  expect_vec_near(m2, {-mu_r * r_eff * fn * 0.6, 0, 0}, 1e-18);
  // Off, no spin, no load.
  EXPECT_EQ(norm(rolling_resistance_torque(0.0, r_eff, fn, {3, 0, 0}, n)), 0.0);
  EXPECT_EQ(norm(rolling_resistance_torque(mu_r, r_eff, fn, {0, 0, 0}, n)), 0.0);
  EXPECT_EQ(norm(rolling_resistance_torque(mu_r, r_eff, 0.0, {3, 0, 0}, n)), 0.0);
  // Below the regularisation rate the torque fades linearly to zero.
  const Vec3 slow = rolling_resistance_torque(mu_r, r_eff, fn, {1e-3, 0, 0}, n, 1e-2);
  expect_vec_near(slow, {-mu_r * r_eff * fn * 0.1, 0, 0}, 1e-18);
}

TEST(ContactRolling, HertzMindlinAppliesItWithTheElasticNormalForce) {
  Material m = paper_material();
  m.rolling_friction = 0.2;
  m.restitution = 1.0;
  const HertzMindlinPair p = make_hertz_mindlin_pair(m, m);
  const double r = 1e-3, delta = 1e-6;
  const ContactGeometry g =
      sphere_sphere_geometry(sphere({0, 0, 0}, r, {}, {0, 50.0, 0}), sphere({2 * r - delta, 0, 0}, r, {}, {0, -50.0, 0}));
  Vec3 xi{};
  const ContactForces f = hertz_mindlin_force(p, g, xi);
  const double fe = hertz_force(p.effective_modulus_pa, r / 2, delta);
  // The spins make a tangential velocity too; remove the tangential-force torque to see the rolling one.
  const Vec3 n_x_ft = cross(g.normal, f.tangential_force_on_i_n);
  const Vec3 rolling_i = f.torque_on_i_n_m - g.contact_arm_i_m * n_x_ft;
  const Vec3 rolling_j = f.torque_on_j_n_m - g.contact_arm_j_m * n_x_ft;
  expect_vec_near(rolling_i, {0, -0.2 * (r / 2) * fe, 0}, 1e-15 * fe);
  expect_vec_near(rolling_j, -rolling_i, 1e-15 * fe);
}

// RollingResistance::off (what the engines run when mu_r = 0) skips the rolling torque; it must give the
// forces and torques that RollingResistance::on gives with mu_r = 0, over random states of both schemes.
TEST(ContactRolling, OffGivesTheForcesOfOnWithZeroRollingFriction) {
  const HertzMindlinPair p = make_hertz_mindlin_pair(paper_material(), paper_material());
  std::mt19937_64 rng(17);
  const double r = 1e-3;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 xj = Vec3{2 * r, 0, 0} + random_vec(rng, 2e-5);
    const ContactGeometry g = sphere_sphere_geometry(sphere({0, 0, 0}, r, random_vec(rng, 0.1), random_vec(rng, 50.0)),
                                                     sphere(xj, r, random_vec(rng, 0.1), random_vec(rng, 50.0)),
                                                     trial % 2 ? TangentialScheme::synchronized : TangentialScheme::standard, 1e-6);
    if (!g.touching()) continue;
    const ContactCoefficients c = hertz_mindlin_coefficients(p, g);
    const SpringDashpotSwitches sw{p.friction, 0.0, p.coulomb_limit, true};
    Vec3 xi_on = random_vec(rng, 1e-7), xi_off = xi_on;
    const ContactForces on = spring_dashpot_force<CoulombLimit::spring_only, true, RollingResistance::on>(c, sw, g, xi_on);
    const ContactForces off = spring_dashpot_force<CoulombLimit::spring_only, true, RollingResistance::off>(c, sw, g, xi_off);
    EXPECT_EQ(on.force_on_i_n, off.force_on_i_n);
    EXPECT_EQ(on.torque_on_i_n_m, off.torque_on_i_n_m);  // == treats -0 and +0 as equal
    EXPECT_EQ(on.torque_on_j_n_m, off.torque_on_j_n_m);
    EXPECT_EQ(xi_on, xi_off);
  }
  EXPECT_EQ(rolling_of(SpringDashpotSwitches{0.5, 0.0}), RollingResistance::off);
  EXPECT_EQ(rolling_of(SpringDashpotSwitches{0.5, 0.01}), RollingResistance::on);
}
