// The generated cases and the rule-based fields, against independent references: analytic
// volumes, an analytic fibre frame, the c_buf bound, exact mesh conformity.

#include "chamber_volume.h"
#include "fibre_field.h"
#include "fibre_rules.h"
#include "geometries.h"
#include "mesh_tags.h"
#include "signed_distance.h"
#include "solid_fields.h"
#include "tet_mesh.h"
#include "valve_surfaces.h"

#include <deal.II/base/mpi.h>

#include <gtest/gtest.h>

#include <cmath>
#include <set>

using namespace heart;

namespace
{
  double norm(const Point3 &a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
  double dot(const Point3 &a, const Point3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  Point3 cross(const Point3 &a, const Point3 &b)
  {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  }
  Point3 vec(const PointField &f, std::size_t v) { return {f.values[3 * v], f.values[3 * v + 1], f.values[3 * v + 2]}; }

  const PointField &field(const SolidFields &s, const std::string &name)
  {
    for (const PointField &f : s.fields)
      if (f.name == name)
        return f;
    throw std::runtime_error("no field " + name);
  }

  /// Truncated ellipsoid cavity volume π r² (2 c / 3 + b - b³ / (3 c²)) for base height b.
  double analytic_cavity(double r, double c, double b) { return M_PI * r * r * (2 * c / 3 + b - b * b * b / (3 * c * c)); }

  struct LeftHeart : ::testing::Test
  {
    static void SetUpTestSuite()
    {
      geometry = new Geometry(left_heart(LeftHeartDimensions{}, 5.0, 0));
      solid    = new TetMesh(submesh(geometry->mesh, tags::is_solid));
      fluid    = new TetMesh(submesh(geometry->mesh, tags::is_fluid));
    }
    static void TearDownTestSuite() { delete geometry, delete solid, delete fluid; }
    static Geometry *geometry;
    static TetMesh  *solid, *fluid;
  };
  Geometry *LeftHeart::geometry = nullptr;
  TetMesh  *LeftHeart::solid = nullptr, *LeftHeart::fluid = nullptr;
} // namespace

TEST_F(LeftHeart, MeshesAreValidTaggedAndConformOnSigma)
{
  using namespace tags;
  EXPECT_NO_THROW(validate(*solid, "solid", {{solid_lv, solid_la, solid_aa, solid_ring}, {epicardium, solid_pv, solid_ao, sigma}, 0.05}));
  EXPECT_NO_THROW(validate(*fluid, "fluid", {{fluid_lv, fluid_la, fluid_aa, fluid_ring}, {fluid_pv, fluid_ao, sigma}, 0.05}));
  EXPECT_NO_THROW(check_conforming(*fluid, "fluid", *solid, "solid", sigma, 1e-12));
  // Four pulmonary-vein inlets: four connected groups of inlet faces would need a graph; the
  // inlet area equals four vein sections to the discretisation of their circles instead.
  double area = 0;
  for (std::size_t f = 0; f < fluid->faces.size(); ++f)
    if (fluid->face_ids[f] == fluid_pv)
    {
      const auto  &t = fluid->faces[f];
      const Point3 a = fluid->points[t[0]], b = fluid->points[t[1]], c = fluid->points[t[2]];
      area += 0.5 * norm(cross({b[0] - a[0], b[1] - a[1], b[2] - a[2]}, {c[0] - a[0], c[1] - a[1], c[2] - a[2]}));
    }
  EXPECT_NEAR(area, 4 * M_PI * 25e-6, 0.05 * 4 * M_PI * 25e-6);
  // The size the coupled scenes need on two cores: a few thousand vertices per domain.
  EXPECT_LT(solid->points.size(), 10000u);
  EXPECT_LT(fluid->points.size(), 10000u);
}

TEST_F(LeftHeart, ChamberVolumesArePlausibleAndConsistent)
{
  // The fluid LV volume (sum of tetrahedra) against the analytic truncated ellipsoid (polygonal
  // boundary error only), and the boundary integral of the solid's Σ part around the LV cavity.
  double lv = 0;
  for (std::size_t c = 0; c < fluid->cells.size(); ++c)
    if (fluid->materials[c] == tags::fluid_lv)
      lv += signed_volume(*fluid, c);
  const double exact = 1e-9 * analytic_cavity(27.5, 62, 14);
  EXPECT_NEAR(lv, exact, 0.015 * exact);
  const auto lv_cavity = submesh(*fluid, [](unsigned int m) { return m == tags::fluid_lv; });
  TetMesh    closed    = lv_cavity;
  // Every boundary face of the LV cavity mesh: Σ faces plus the untagged faces towards the ring.
  std::map<std::array<unsigned int, 3>, int> count;
  for (const auto &c : closed.cells)
    for (int skip = 0; skip < 4; ++skip)
    {
      std::array<unsigned int, 3> f;
      for (int i = 0, k = 0; i < 4; ++i)
        if (i != skip)
          f[k++] = c[i];
      std::sort(f.begin(), f.end());
      ++count[f];
    }
  closed.faces.clear(), closed.face_ids.clear();
  for (const auto &[f, n] : count)
    if (n == 1)
      closed.faces.push_back(f), closed.face_ids.push_back(1);
  EXPECT_NEAR(enclosed_volume(closed.points, oriented_faces(closed, 1)), lv, 1e-12 * lv);
}

TEST_F(LeftHeart, ControlVolumesAndValvesLieInsideTheBlood)
{
  // Distance to the whole blood boundary (Σ, the vessel sections), oriented out of the fluid:
  // negative inside the blood.
  TriangleSurface boundary{fluid->points, {}};
  for (unsigned int id : {tags::sigma, tags::fluid_pv, tags::fluid_ao})
    for (const auto &t : oriented_faces(*fluid, id))
      boundary.triangles.push_back(t);
  const SignedDistance phi(boundary);
  ASSERT_EQ(geometry->control_volumes.size(), 3u);
  for (const CaseControlVolume &cv : geometry->control_volumes)
    EXPECT_LT(phi(cv.centre), -cv.radius) << cv.name << " sphere must lie inside the blood";
  // The valve rims lie on the analytic orifice circle, which the faceted wall cuts by at most
  // the sagitta of its longest edge, h_max² / (8 R).
  const double h_max = statistics(*fluid).h_max;
  for (const ValvePlacement &v : geometry->valves)
  {
    const ValveSurface s = make_valve(v, 0.8, 1e-3);
    double             worst = -1;
    for (const auto *configuration : {&s.reference, &s.other})
      for (const Point3 &x : *configuration)
        worst = std::max(worst, phi(x));
    EXPECT_LT(worst, h_max * h_max / (8 * v.radius)) << v.name << " valve reaches outside the blood";
    std::printf("%s: largest distance outside the faceted wall %.3f mm (bound %.3f mm)\n", v.name.c_str(),
                1e3 * worst, 1e3 * h_max * h_max / (8 * v.radius));
  }
}

TEST_F(LeftHeart, FibresOrthonormalBufferBoundedAndSmooth)
{
  SolidFieldSettings settings;
  settings.stimulus_rules = {{0.3, 0}, {0.55, 120}, {0.55, 240}};
  Timers            timers;
  const SolidFields s = compute_solid_fields(MPI_COMM_WORLD, *solid, settings, timers);
  const PointField &f = field(s, "f0"), &sh = field(s, "s0"), &n = field(s, "n0");
  for (std::size_t v = 0; v < solid->points.size(); ++v)
  {
    ASSERT_NEAR(norm(vec(f, v)), 1, 1e-12) << "vertex " << v;
    ASSERT_NEAR(norm(vec(sh, v)), 1, 1e-12);
    ASSERT_NEAR(dot(vec(f, v), vec(sh, v)), 0, 1e-12);
    ASSERT_NEAR(norm(cross(vec(f, v), vec(sh, v))) - dot(cross(vec(f, v), vec(sh, v)), vec(n, v)), 0, 1e-12);
  }
  const PointField &psi = field(s, "psi"), &c_buf = field(s, "c_buf");
  std::set<unsigned int> ring, lv;
  for (std::size_t c = 0; c < solid->cells.size(); ++c)
    (solid->materials[c] == tags::solid_ring ? ring : lv).insert(solid->cells[c].begin(), solid->cells[c].end());
  for (std::size_t v = 0; v < solid->points.size(); ++v)
  {
    ASSERT_GE(psi.values[v], -1e-10);
    ASSERT_LE(psi.values[v], 1 + 1e-10);
    ASSERT_GE(c_buf.values[v], 0);
    ASSERT_LE(c_buf.values[v], 1);
  }
  for (unsigned int v : ring)
    ASSERT_NEAR(c_buf.values[v], 0, 1e-12) << "c_buf vanishes on the ring";
  // Smooth: c_buf = g(ψ) with |g'| <= π / (2 ψ_th), so along every edge |Δc_buf| <= π/(2 ψ_th_min) |Δψ|.
  const double bound = M_PI / (2 * settings.psi_threshold_la);
  for (const auto &c : solid->cells)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        ASSERT_LE(std::abs(c_buf.values[c[i]] - c_buf.values[c[j]]), bound * std::abs(psi.values[c[i]] - psi.values[c[j]]) + 1e-12);
  // ψ takes its value 1 somewhere in the LV and the buffer reaches 1 there.
  EXPECT_NEAR(*std::max_element(c_buf.values.begin(), c_buf.values.end()), 1, 1e-12);
  ASSERT_EQ(s.stimulus_points.size(), 3u);
}

TEST(Ventricle, CavityVolumeAndHelixAnglesAgainstTheAnalyticEllipsoid)
{
  const EllipsoidDimensions d;
  const Geometry            g     = truncated_ellipsoid(d, 3.0);
  const double              exact = 1e-9 * analytic_cavity(d.endo_radius, d.endo_length, d.base);
  const double volume = -enclosed_volume(g.mesh.points, oriented_faces(g.mesh, tags::sigma));
  EXPECT_NEAR(volume, exact, 0.01 * exact);

  SolidFieldSettings settings;
  Timers             timers;
  const SolidFields  s = compute_solid_fields(MPI_COMM_WORLD, g.mesh, settings, timers);
  // The independent frame at a surface vertex: outward normal of the ellipsoid through it,
  // meridional direction towards the base, circumferential e_L x e_T.
  auto helix = [&](std::size_t v, double r, double c) {
    const Point3 &p = g.mesh.points[v];
    Point3 normal{p[0] / (r * r), p[1] / (r * r), p[2] / (c * c)};
    const double nn = norm(normal);
    for (double &x : normal) x /= nn;
    Point3       up{0, 0, 1};
    const double un = dot(up, normal);
    Point3       e_l{up[0] - un * normal[0], up[1] - un * normal[1], up[2] - un * normal[2]};
    const double ln = norm(e_l);
    for (double &x : e_l) x /= ln;
    return helix_angle(vec(field(s, "f0"), v), cross(e_l, normal), e_l);
  };
  std::set<unsigned int> endo, epi;
  for (std::size_t f = 0; f < g.mesh.faces.size(); ++f)
    (g.mesh.face_ids[f] == tags::sigma ? endo : g.mesh.face_ids[f] == tags::epicardium ? epi : endo)
      .insert(g.mesh.faces[f].begin(), g.mesh.faces[f].end());
  // Away from the apex (where the frame is singular) and from the base rim.
  auto interior = [&](unsigned int v) { const double z = 1e3 * g.mesh.points[v][2]; return z > -0.7 * d.endo_length && z < d.base - 6; };
  double worst_endo = 0, worst_epi = 0, sum = 0;
  int    count = 0;
  for (unsigned int v : endo)
    if (interior(v) && field(s, "transmural").values[v] < 1e-12)
    {
      const double e = std::abs(helix(v, 1e-3 * d.endo_radius, 1e-3 * d.endo_length) - 60);
      worst_endo = std::max(worst_endo, e), sum += e, ++count;
    }
  for (unsigned int v : epi)
    if (interior(v))
    {
      const double e = std::abs(helix(v, 1e-3 * (d.endo_radius + d.wall_radial), 1e-3 * (d.endo_length + d.wall_apical)) + 60);
      worst_epi = std::max(worst_epi, e), sum += e, ++count;
    }
  std::printf("helix-angle deviation: worst endo %.2f deg, epi %.2f deg, mean %.2f deg over %d vertices\n", worst_endo, worst_epi, sum / count, count);
  EXPECT_LT(worst_endo, 2.0);
  EXPECT_LT(worst_epi, 2.0);
}

TEST(LandEllipsoid, CavityVolumeWithinOnePercentAndAnalyticFibres)
{
  const Geometry g     = truncated_ellipsoid({7, 17, 3, 3, 5}, 1.0);
  const double   exact = 1e-9 * analytic_cavity(7, 17, 5);
  EXPECT_NEAR(-enclosed_volume(g.mesh.points, oriented_faces(g.mesh, tags::sigma)), exact, 0.01 * exact);
  // Land 2015 problem 3: α = +90° on the endocardium (fibres along the meridian), -90° on the
  // epicardium, 0 (circumferential) at mid-wall.
  const FibreFrame endo = land_ellipsoid_frame({7, 0, 0}, 7, 17, 3, 3, 90, -90);
  const FibreFrame mid  = land_ellipsoid_frame({8.5 * std::sin(1.0), 0, 18.5 * -std::cos(1.0)}, 7, 17, 3, 3, 90, -90);
  EXPECT_NEAR(std::abs(endo.f[2]), 1, 1e-12);
  EXPECT_NEAR(std::abs(mid.f[1]), 1, 1e-9);
  // Off the equator: on the endocardium and epicardium the fibre is the meridian's tangent,
  // taken here by a central difference of the ellipsoid's own points along u; half-way through
  // the wall it is circumferential.
  for (const double u : {-2.9, -2.4, -1.9, -1.4})
    for (const double phi : {0.3, 2.0, -2.5})
      for (const double t : {0.0, 0.5, 1.0})
      {
        const double a = 7 + 3 * t, c = 17 + 3 * t, h = 1e-6;
        auto on = [&](double w) { return Point3{-a * std::sin(w) * std::cos(phi), -a * std::sin(w) * std::sin(phi), c * std::cos(w)}; };
        const Point3 x = on(u), up = on(u + h), down = on(u - h);
        Point3 tangent{up[0] - down[0], up[1] - down[1], up[2] - down[2]};
        const double length = std::hypot(tangent[0], tangent[1], tangent[2]);
        const FibreFrame r = land_ellipsoid_frame(x, 7, 17, 3, 3, 90, -90);
        const double along = (r.f[0] * tangent[0] + r.f[1] * tangent[1] + r.f[2] * tangent[2]) / length;
        const double around = -r.f[0] * std::sin(phi) + r.f[1] * std::cos(phi);
        EXPECT_NEAR(std::abs(t == 0.5 ? around : along), 1, 1e-6) << "u " << u << ", phi " << phi << ", t " << t;
      }
}

TEST(LandEllipsoid, CaseFibresFollowTheRuleInsideTheCells)
{
  // The case's fibres at one point per cell against the analytic rule there, at h = 2 mm (one
  // or two cells across the wall, through which the helix turns by 180°): evaluated from the
  // rule's coordinates, and, for comparison, interpolated from the vertex frames.
  const Geometry      g = truncated_ellipsoid({7, 17, 3, 3, 5}, 2.0);
  SolidFieldSettings  settings;
  settings.rule = SolidFieldSettings::Rule::land_ellipsoid;
  Timers              timers;
  const SolidFields   s = compute_solid_fields(MPI_COMM_WORLD, g.mesh, settings, timers);
  const FibreField    rule(s.fields), vertices({s.fields[0], s.fields[1], s.fields[2]});
  ASSERT_TRUE(rule.has_rule());
  const dealii::Point<3> unit(0.2, 0.3, 0.15);
  double rule_error = 0, vertex_error = 0, worst = 0;
  for (std::size_t c = 0; c < g.mesh.cells.size(); ++c)
  {
    Point3 x{0, 0, 0};
    const double lambda[4] = {1 - unit[0] - unit[1] - unit[2], unit[0], unit[1], unit[2]};
    for (unsigned int k = 0; k < 4; ++k)
      for (unsigned int d = 0; d < 3; ++d)
        x[d] += 1e3 * lambda[k] * g.mesh.points[g.mesh.cells[c][k]][d];
    const FibreFrame exact = land_ellipsoid_frame(x);
    auto angle = [&](const dealii::Tensor<1, 3> &f) {
      return std::acos(std::min(1.0, std::abs(f[0] * exact.f[0] + f[1] * exact.f[1] + f[2] * exact.f[2]))) * 180 / M_PI;
    };
    const double e = angle(rule.at(g.mesh, c, unit)[0]);
    rule_error += e / g.mesh.cells.size(), worst = std::max(worst, e);
    vertex_error += angle(vertices.at(g.mesh, c, unit)[0]) / g.mesh.cells.size();
  }
  std::cout << "mean fibre angle error: rule " << rule_error << "°, interpolated vertex frames " << vertex_error
            << "°; worst (rule) " << worst << "°\n";
  EXPECT_LT(rule_error, 5.0); // measured 3.9°, the cells over 10° all in the apical cap (z < -14.7 mm)
  EXPECT_GT(vertex_error, 20.0) << "the comparison is no longer the one documented";
}

TEST(Valves, OpenAndClosedConfigurationsKeepTheLeafletLength)
{
  const double         R = 0.0125, z0 = 0.016;
  const ValvePlacement av{"AV", {0.01, 0, z0}, {0, 0, 1}, R, false};
  const ValveSurface   s = make_valve(av, 0.8, 1e-3);
  ASSERT_EQ(s.reference.size(), s.other.size());
  auto radius = [](const Point3 &p) { return std::hypot(p[0] - 0.01, p[1]); };
  std::size_t n_angular = 0;
  for (const Point3 &p : s.reference)
  {
    EXPECT_NEAR(p[2], z0, 1e-15) << "the closed AV lies in the orifice plane";
    n_angular += std::abs(radius(p) - R) < 1e-12;
  }
  ASSERT_GT(n_angular, 11u);
  const std::size_t tip = s.reference.size() - n_angular; // first vertex of the last ring
  for (std::size_t j = 0; j < n_angular; ++j)
  {
    auto length = [](const Point3 &a, const Point3 &b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); };
    EXPECT_NEAR(length(s.reference[j], s.reference[tip + j]), 0.95 * R, 1e-12);
    EXPECT_NEAR(length(s.other[j], s.other[tip + j]), 0.95 * R, 1e-12) << "the leaflet keeps its length";
    EXPECT_NEAR(radius(s.other[tip + j]), 0.8 * R, 1e-12) << "open tips free 80% of the radius";
    EXPECT_GT(s.other[tip + j][2], z0) << "the AV opens downstream";
  }
}

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
