#include "geometries.h"

#include "errors.h"
#include "mesh_tags.h"

#include <algorithm>
#include <cmath>

namespace heart
{
  namespace
  {
    constexpr double mm = 1e-3;

    Point3 scaled(const Point3 &p, double f) { return {f * p[0], f * p[1], f * p[2]}; }
    Point3 unit(const Point3 &p)
    {
      const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      return {p[0] / n, p[1] / n, p[2] / n};
    }

    /// Half-space z < z0 (or z > z0), as a box much larger than any geometry here.
    occ::Shape below(double z0) { return occ::box({-1e4, -1e4, -1e4}, {1e4, 1e4, z0}); }
    occ::Shape above(double z0) { return occ::box({-1e4, -1e4, z0}, {1e4, 1e4, 1e4}); }

    /// Distance from the centre of an axis-aligned ellipsoid to its surface along unit d.
    double ray_to_ellipsoid(const Point3 &semi, const Point3 &d)
    {
      double s = 0;
      for (int i = 0; i < 3; ++i)
        s += d[i] * d[i] / (semi[i] * semi[i]);
      return 1 / std::sqrt(s);
    }
  } // namespace

  Geometry left_heart(const LeftHeartDimensions &d, double h, double h_valves)
  {
    GmshModel model("left_heart");
    // The LV: both ellipsoids centred at the origin, cut at the base plane.
    const double zb = d.lv_base_height, zt = zb + d.ring_thickness;
    const Point3 endo{d.lv_endo_radius, d.lv_endo_radius, d.lv_endo_length};
    const Point3 epi{endo[0] + d.lv_wall, endo[1] + d.lv_wall, endo[2] + d.lv_wall};
    if (zb >= endo[2] || zb <= 0)
      throw InputError("Geometry/LV base height must lie between 0 and the endocardial long semi-axis");
    const double base_endo = endo[0] * std::sqrt(1 - zb * zb / (endo[2] * endo[2]));
    const double base_epi  = epi[0] * std::sqrt(1 - zb * zb / (epi[2] * epi[2]));

    // The two orifices side by side on the x axis of the base: mitral at -x, aortic at +x, the
    // pair centred in the base so that both lie over the LV cavity.
    const double span = 2 * d.mitral_radius + d.orifice_gap + 2 * d.aortic_radius;
    if (span > 2 * base_endo - 2)
      throw InputError("Geometry: the mitral and aortic orifices (" + std::to_string(span) +
                       " mm together) do not fit in the LV base (" + std::to_string(2 * base_endo) +
                       " mm); enlarge the LV or shrink the orifices");
    const double xm = -span / 2 + d.mitral_radius, xa = span / 2 - d.aortic_radius;

    occ::Shape lv_blood = occ::intersect(occ::ellipsoid({0, 0, 0}, endo), below(zb));
    occ::Shape lv_outer = occ::intersect(occ::ellipsoid({0, 0, 0}, epi), below(zb));
    occ::Shape mitral   = occ::cylinder({xm, 0, zb}, {0, 0, d.ring_thickness}, d.mitral_radius);
    occ::Shape aortic   = occ::cylinder({xa, 0, zb}, {0, 0, d.ring_thickness}, d.aortic_radius);
    occ::Shape plate    = occ::cylinder({0, 0, zb}, {0, 0, d.ring_thickness}, base_epi);

    // The LA: an ellipsoidal body behind (-x of) the mitral orifice, joined to it by a neck and
    // fed by pulmonary veins; it keeps la_clearance from the aortic tube.
    const Point3 la_in{d.la_semi_axes[0], d.la_semi_axes[1], d.la_semi_axes[2]};
    const Point3 la_out{la_in[0] + d.la_wall, la_in[1] + d.la_wall, la_in[2] + d.la_wall};
    const double aa_outer_radius = d.aortic_radius + d.aa_wall;
    const Point3 la_c{xa - aa_outer_radius - d.la_clearance - la_out[0], 0, zt + d.la_clearance + la_out[2]};
    auto la_shape = [&](double extra) {
      occ::Shape s = occ::ellipsoid(la_c, {la_in[0] + extra, la_in[1] + extra, la_in[2] + extra});
      s = occ::fuse(s, occ::cylinder({xm, 0, zt}, {0, 0, la_c[2] - zt}, d.mitral_radius + extra));
      // Pulmonary veins leave the body from its back and sides, slightly upwards.
      for (unsigned int k = 0; k < d.n_pv; ++k)
      {
        const double theta = M_PI * (100.0 + 160.0 * k / std::max(1u, d.n_pv - 1)) / 180.0;
        const Point3 dir   = unit({std::cos(theta), std::sin(theta), 0.35});
        const double reach = ray_to_ellipsoid(la_out, dir) + d.pv_length;
        s = occ::fuse(s, occ::cylinder(la_c, scaled(dir, reach), d.pv_radius + extra));
      }
      return occ::intersect(s, above(zt));
    };
    occ::Shape la_blood = la_shape(0);
    occ::Shape la_outer = la_shape(d.la_wall);

    occ::Shape aa_blood = occ::cylinder({xa, 0, zt}, {0, 0, d.aa_length}, d.aortic_radius);
    occ::Shape aa_outer = occ::cylinder({xa, 0, zt}, {0, 0, d.aa_length}, aa_outer_radius);

    // Solids: each wall minus the blood it holds. Between the mitral neck and the aortic root the
    // two walls would meet in thin slivers; that tissue is the fibrous aortomitral curtain
    // (anatomically part of the fibrous skeleton), so a block there joins the ring.
    const double curtain_half_width = 0.7 * std::min(d.mitral_radius, d.aortic_radius);
    occ::Shape curtain = occ::cut(occ::box({xm, -curtain_half_width, zt}, {xa, curtain_half_width, la_c[2] + 0.1 * la_in[2]}),
                                  occ::fuse(occ::copy(la_blood), occ::copy(aa_blood)));
    occ::Shape lv_wall = occ::cut(lv_outer, occ::copy(lv_blood));
    occ::Shape ring    = occ::fuse(occ::cut(plate, occ::fuse(occ::copy(mitral), occ::copy(aortic))), occ::copy(curtain));
    occ::Shape la_wall = occ::cut(occ::cut(la_outer, occ::copy(la_blood)), occ::copy(curtain));
    occ::Shape aa_wall = occ::cut(occ::cut(aa_outer, occ::copy(aa_blood)), curtain);

    model.add(lv_wall, tags::solid_lv, "LV wall");
    model.add(la_wall, tags::solid_la, "LA wall");
    model.add(aa_wall, tags::solid_aa, "aortic wall");
    model.add(ring, tags::solid_ring, "atrioventricular ring");
    model.add(lv_blood, tags::fluid_lv, "LV cavity");
    model.add(la_blood, tags::fluid_la, "LA cavity");
    model.add(aa_blood, tags::fluid_aa, "aortic lumen");
    model.add(occ::fuse(mitral, aortic), tags::fluid_ring, "valve orifices");
    model.fragment();

    std::vector<BoundarySection> sections;
    for (unsigned int k = 0; k < d.n_pv; ++k)
    {
      const double theta = M_PI * (100.0 + 160.0 * k / std::max(1u, d.n_pv - 1)) / 180.0;
      const Point3 dir   = unit({std::cos(theta), std::sin(theta), 0.35});
      const double reach = ray_to_ellipsoid(la_out, dir) + d.pv_length;
      const Point3 end{la_c[0] + reach * dir[0], la_c[1] + reach * dir[1], la_c[2] + reach * dir[2]};
      sections.push_back({end, dir, d.pv_radius + d.la_wall + 1e-3, tags::solid_pv, tags::fluid_pv});
    }
    sections.push_back({{xa, 0, zt + d.aa_length}, {0, 0, 1}, aa_outer_radius + 1e-3, tags::solid_ao, tags::fluid_ao});

    const double zv = zb + 0.5 * d.ring_thickness;
    if (h_valves > 0 && h_valves < h)
      model.set_size(h, {{xm, 0, zv}, {xa, 0, zv}}, 1.5 * std::max(d.mitral_radius, d.aortic_radius), h_valves);
    else
      model.set_size(h);

    Geometry g;
    g.mesh           = model.mesh(sections);
    g.lv_axis        = {0, 0, 1};
    g.lv_base_centre = {0, 0, zb * mm};
    g.valves = {{"MV", scaled({xm, 0, zv}, mm), {0, 0, -1}, d.mitral_radius * mm, true},
                {"AV", scaled({xa, 0, zv}, mm), {0, 0, 1}, d.aortic_radius * mm, false}};
    g.control_volumes = {{"LV", {0, 0, -0.3 * endo[2] * mm}, 0.35 * endo[0] * mm},
                         {"LA", scaled(la_c, mm), 0.4 * std::min(la_in[0], la_in[2]) * mm},
                         {"AA", scaled({xa, 0, zt + 0.6 * d.aa_length}, mm), 0.5 * d.aortic_radius * mm}};
    return g;
  }

  Geometry truncated_ellipsoid(const EllipsoidDimensions &d, double h)
  {
    GmshModel    model("truncated_ellipsoid");
    const Point3 endo{d.endo_radius, d.endo_radius, d.endo_length};
    const Point3 epi{endo[0] + d.wall_radial, endo[1] + d.wall_radial, endo[2] + d.wall_apical};
    if (d.base <= -endo[2] || d.base >= endo[2])
      throw InputError("Geometry/Ellipsoid base must cut the endocardium (|base| < long semi-axis)");
    occ::Shape blood = occ::intersect(occ::ellipsoid({0, 0, 0}, endo), below(d.base));
    occ::Shape outer = occ::intersect(occ::ellipsoid({0, 0, 0}, epi), below(d.base));
    model.add(occ::cut(outer, blood), tags::solid_lv, "ventricle wall");
    model.fragment();
    model.set_size(h);
    Geometry g;
    // Solid only: the endocardium is the boundary the cavity pressure acts on, tagged Σ.
    const double r_base = epi[0] * std::sqrt(1 - d.base * d.base / (epi[2] * epi[2]));
    // The endocardium is told from the epicardium by the median of its nodes' endocardial
    // ellipsoid function, which is 1 on it and about (r_s / (r_s + wall))^2 on the epicardium.
    auto rule = [endo](const std::vector<Point3> &nodes, bool) {
      std::vector<double> level;
      for (const Point3 &p : nodes)
        level.push_back((p[0] * p[0] + p[1] * p[1]) / (endo[0] * endo[0]) + p[2] * p[2] / (endo[2] * endo[2]));
      std::nth_element(level.begin(), level.begin() + level.size() / 2, level.end());
      return std::abs(level[level.size() / 2] - 1) < 0.05 ? tags::sigma : tags::epicardium;
    };
    g.mesh           = model.mesh({{{0, 0, d.base}, {0, 0, 1}, r_base + 1e-3, tags::base, tags::base}}, rule);
    g.lv_axis        = {0, 0, 1};
    g.lv_base_centre = {0, 0, d.base * mm};
    return g;
  }

  Geometry box(const Point3 &lower, const Point3 &upper, double h, const std::vector<BoundarySection> &sections)
  {
    GmshModel model("box");
    model.add(occ::box(lower, upper), tags::solid_lv, "box");
    model.fragment();
    model.set_size(h);
    Geometry g;
    g.mesh = model.mesh(sections);
    return g;
  }

  Geometry tube(double length, double radius, double wall, double h, double valve_position)
  {
    GmshModel model(wall > 0 ? "elastic_tube" : "pipe");
    model.add(occ::cylinder({0, 0, 0}, {0, 0, length}, radius), tags::fluid_lv, "lumen");
    if (wall > 0)
      model.add(occ::cut(occ::cylinder({0, 0, 0}, {0, 0, length}, radius + wall),
                         occ::cylinder({0, 0, 0}, {0, 0, length}, radius)),
                tags::solid_aa, "wall");
    model.fragment();
    model.set_size(h);
    const double r = radius + wall + 1e-3;
    Geometry     g;
    // Inlet sections play the venous role (id *_pv), outlets the aortic one (id *_ao).
    g.mesh = model.mesh({{{0, 0, 0}, {0, 0, -1}, r, tags::solid_pv, tags::fluid_pv},
                         {{0, 0, length}, {0, 0, 1}, r, tags::solid_ao, tags::fluid_ao}});
    if (valve_position > 0)
    {
      const double z = valve_position * length;
      g.valves       = {{"valve", scaled({0, 0, z}, mm), {0, 0, 1}, radius * mm, false}};
      g.control_volumes = {{"upstream", scaled({0, 0, z - 2 * radius}, mm), 0.6 * radius * mm},
                           {"downstream", scaled({0, 0, z + 2 * radius}, mm), 0.6 * radius * mm}};
    }
    return g;
  }

  Geometry dfg_channel(double h, double h_obstacle)
  {
    // Schäfer & Turek 1996 (Notes Numer Fluid Mech 52:547), 3D-1Z; lengths in mm.
    GmshModel  model("dfg_channel");
    occ::Shape channel  = occ::box({0, 0, 0}, {2500, 410, 410});
    occ::Shape cylinder = occ::cylinder({500, 200, 0}, {0, 0, 410}, 50);
    model.add(occ::cut(channel, cylinder), tags::fluid_lv, "channel");
    model.fragment();
    model.set_size(h, {{500, 200, 205}}, 150, h_obstacle);
    Geometry g;
    // The cylinder's faces are the obstacle of the drag and lift integrals.
    auto rule = [](const std::vector<Point3> &nodes, bool) {
      for (const Point3 &p : nodes)
        if (std::abs(std::hypot(p[0] - 500, p[1] - 200) - 50) > 1e-6 * 50)
          return tags::sigma;
      return tags::obstacle;
    };
    g.mesh = model.mesh({{{0, 205, 205}, {-1, 0, 0}, 400, tags::solid_pv, tags::fluid_pv},
                         {{2500, 205, 205}, {1, 0, 0}, 400, tags::solid_ao, tags::fluid_ao}},
                        rule);
    return g;
  }
} // namespace heart
