#include "valve_surfaces.h"

#include "errors.h"

#include <cmath>

namespace heart
{
  ValveSurface make_valve(const ValvePlacement &valve, double open_radius_ratio, double h)
  {
    // An orthonormal basis (e1, e2) of the orifice plane.
    const Point3 &a = valve.axis;
    Point3 e1 = std::abs(a[0]) < 0.9 ? Point3{0, -a[2], a[1]} : Point3{-a[2], 0, a[0]};
    double n  = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (double &x : e1) x /= n;
    const Point3 e2{a[1] * e1[2] - a[2] * e1[1], a[2] * e1[0] - a[0] * e1[2], a[0] * e1[1] - a[1] * e1[0]};

    const double R = valve.radius, r0 = 0.05 * R, leaflet = R - r0;
    const double r_open = open_radius_ratio * R;
    const double rise   = std::sqrt(std::max(0.0, leaflet * leaflet - (R - r_open) * (R - r_open)));
    const unsigned int n_radial  = std::max(2u, unsigned(std::ceil(leaflet / h)));
    const unsigned int n_angular = std::max(12u, unsigned(std::ceil(2 * M_PI * R / h)));

    auto point = [&](double radius, double axial, double theta) {
      Point3 p;
      for (int d = 0; d < 3; ++d)
        p[d] = valve.centre[d] + axial * a[d] + radius * (std::cos(theta) * e1[d] + std::sin(theta) * e2[d]);
      return p;
    };
    ValveSurface s{valve.name, {}, {}, {}, valve.open_in_reference};
    for (unsigned int i = 0; i <= n_radial; ++i)
    {
      const double lambda = double(i) / n_radial; // 0 at the rim, 1 at the leaflet tip
      for (unsigned int j = 0; j < n_angular; ++j)
      {
        const double theta  = 2 * M_PI * j / n_angular;
        const Point3 closed = point(R - lambda * leaflet, 0, theta);
        const Point3 open   = point(R - lambda * (R - r_open), lambda * rise, theta);
        s.reference.push_back(valve.open_in_reference ? open : closed);
        s.other.push_back(valve.open_in_reference ? closed : open);
      }
    }
    // Triangles ordered so that their normals point along the axis on the closed disc.
    for (unsigned int i = 0; i < n_radial; ++i)
      for (unsigned int j = 0; j < n_angular; ++j)
      {
        const unsigned int k = (j + 1) % n_angular;
        const unsigned int a0 = i * n_angular + j, a1 = i * n_angular + k;
        const unsigned int b0 = (i + 1) * n_angular + j, b1 = (i + 1) * n_angular + k;
        s.triangles.push_back({a0, a1, b1});
        s.triangles.push_back({a0, b1, b0});
      }
    return s;
  }
} // namespace heart
