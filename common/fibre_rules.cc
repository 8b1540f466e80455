#include "fibre_rules.h"

#include "errors.h"

#include <algorithm>
#include <cmath>

namespace heart
{
  namespace
  {
    constexpr double degree = M_PI / 180;

    double dot(const Point3 &a, const Point3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
    Point3 cross(const Point3 &a, const Point3 &b)
    {
      return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    }
    Point3 combine(double a, const Point3 &x, double b, const Point3 &y)
    {
      return {a * x[0] + b * y[0], a * x[1] + b * y[1], a * x[2] + b * y[2]};
    }
    Point3 normalised(const Point3 &x, const char *what)
    {
      const double n = std::sqrt(dot(x, x));
      if (!(n > 1e-300))
        throw RunError(std::string("fibres: the ") + what + " direction vanishes at a vertex");
      return {x[0] / n, x[1] / n, x[2] / n};
    }

    FibreFrame rotate(const Point3 &e_c, const Point3 &e_l, const Point3 &e_t, double alpha, double beta)
    {
      FibreFrame frame;
      frame.f = combine(std::cos(alpha), e_c, std::sin(alpha), e_l);
      frame.s = combine(std::cos(beta), e_t, std::sin(beta), cross(frame.f, e_t));
      frame.n = cross(frame.f, frame.s);
      return frame;
    }
  } // namespace

  std::optional<FibreFrame> rotated_frame(const Point3 &grad_t, const Point3 &grad_l, double helix, double sheet)
  {
    // The wall normal first, then the longitudinal direction within the wall's tangent plane:
    // Bayer et al. orthogonalise the other way round, which tilts the fibres out of the wall
    // where ∇ab is not tangent to it (near the apex: helix angles off by up to 3° at h = 5 mm).
    const double normal = dot(grad_t, grad_t);
    if (!(normal > 0))
      return std::nullopt;
    const Point3 e_t = combine(1 / std::sqrt(normal), grad_t, 0, grad_t);
    const Point3 l   = combine(1, grad_l, -dot(grad_l, e_t), e_t);
    if (!(dot(l, l) > 1e-12 * dot(grad_l, grad_l)) || dot(l, l) == 0)
      return std::nullopt;
    const Point3 e_l = normalised(l, "longitudinal");
    return rotate(cross(e_l, e_t), e_l, e_t, degree * helix, degree * sheet);
  }

  FibreFrame bayer_frame(double d, const Point3 &grad_d, const Point3 &grad_ab, const FibreAngles &a,
                         const Point3 &fallback_transmural, const Point3 &fallback_longitudinal)
  {
    const Point3 e_t   = dot(grad_d, grad_d) > 0 ? grad_d : fallback_transmural;
    const double t     = std::clamp(d, 0.0, 1.0);
    const double helix = a.helix_endo + (a.helix_epi - a.helix_endo) * t;
    const double sheet = a.sheet_endo + (a.sheet_epi - a.sheet_endo) * t;
    // Inside a Dirichlet set (the apex region) ∇ab vanishes: the long axis takes its place, and
    // where even that is normal to the wall (the apex itself) any tangent direction will do.
    for (const Point3 &l : {grad_ab, fallback_longitudinal, Point3{1, 0, 0}, Point3{0, 1, 0}})
      if (const auto frame = rotated_frame(e_t, l, helix, sheet))
        return *frame;
    throw RunError("fibres: the transmural direction vanishes at a vertex");
  }

  std::pair<double, double> land_ellipsoid_coordinates(const Point3 &x, double r_s, double r_l, double w_s, double w_l)
  {
    const double rho = std::hypot(x[0], x[1]);
    auto level = [&](double t) {
      const double a = r_s + w_s * t, c = r_l + w_l * t;
      return rho * rho / (a * a) + x[2] * x[2] / (c * c) - 1;
    };
    // level decreases with t (the ellipsoids grow); bisection on [0, 1] after clamping the ends.
    double lo = 0, hi = 1;
    if (level(lo) <= 0) hi = lo;
    else if (level(hi) >= 0) lo = hi;
    for (int i = 0; i < 60 && hi - lo > 1e-14; ++i)
    {
      const double mid = 0.5 * (lo + hi);
      (level(mid) > 0 ? lo : hi) = mid;
    }
    const double t = 0.5 * (lo + hi);
    // Land et al. 2015: x = a sin u cos v, y = a sin u sin v, z = c cos u with u in [-π, 0].
    return {t, std::atan2(-rho / (r_s + w_s * t), x[2] / (r_l + w_l * t))};
  }

  FibreFrame land_ellipsoid_frame(const Point3 &x, double r_s, double r_l, double w_s, double w_l,
                                  double helix_endo, double helix_epi)
  {
    const auto [t, u] = land_ellipsoid_coordinates(x, r_s, r_l, w_s, w_l);
    const double a = r_s + w_s * t, c = r_l + w_l * t;
    // As sin u <= 0, the point's azimuth φ = atan2(y, x) is v + π: cos v = -cos φ, sin v = -sin φ,
    // so ∂x/∂u = (-a cos u cos φ, -a cos u sin φ, -c sin u), the meridian's tangent, and
    // ∂x/∂v = -a sin u (-sin φ, cos φ, 0), whose direction stays defined at the apex.
    const double phi = std::atan2(x[1], x[0]);
    const Point3 e_u = normalised({-a * std::cos(u) * std::cos(phi), -a * std::cos(u) * std::sin(phi), -c * std::sin(u)}, "meridional");
    const Point3 e_v{-std::sin(phi), std::cos(phi), 0};
    const Point3 e_t = cross(e_v, e_u); // completes the right-handed tangent frame (normal)
    return rotate(e_v, e_u, normalised(e_t, "normal"), degree * (helix_endo + (helix_epi - helix_endo) * t), 0);
  }

  double helix_angle(const Point3 &f, const Point3 &e_c, const Point3 &e_l)
  {
    return std::atan2(dot(f, e_l), dot(f, e_c)) / degree;
  }

  double buffer_function(double psi, double psi_threshold)
  {
    return 0.5 * (1 - std::cos(M_PI * std::min(psi, psi_threshold) / psi_threshold));
  }
} // namespace heart
