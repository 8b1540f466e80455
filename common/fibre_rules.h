#pragma once

#include "tet_mesh.h"

#include <optional>
#include <utility>

namespace heart
{
  /// An orthonormal fibre (f), sheet (s) and sheet-normal (n) frame, n = f x s.
  struct FibreFrame
  {
    Point3 f, s, n;
  };

  /// Helix and sheet angles in degrees, linear in the transmural depth (0 endo, 1 epi).
  struct FibreAngles
  {
    double helix_endo = 60, helix_epi = -60, sheet_endo = 0, sheet_epi = 0;
  };

  /// Bayer, Blake, Plank, Trayanova 2012 (Ann Biomed Eng 40:2243), LV part. From the transmural
  /// depth d and the gradients of d and of the apicobasal coordinate: e_T = ∇d/|∇d|, e_L = ∇ab
  /// made orthogonal to e_T (tangent to the wall), e_C = e_L x e_T (counter-clockwise seen from
  /// the base when e_L points to the base). The fibre is rotated from e_C towards e_L by the helix
  /// angle α(d), the sheet is e_T rotated about f by the sheet angle β(d). Where a gradient
  /// vanishes (a vertex whose cells all lie in one Dirichlet set) the fallback direction (the
  /// outward radial direction, the chamber's long axis) is used instead.
  FibreFrame bayer_frame(double depth, const Point3 &grad_depth, const Point3 &grad_apicobasal,
                         const FibreAngles &angles, const Point3 &fallback_transmural,
                         const Point3 &fallback_longitudinal);

  /// The rule's frame from the gradients of a transmural coordinate (the wall normal e_T, endo to
  /// epi) and of a longitudinal one (e_L, made tangent to the wall, apex to base): e_C = e_L x e_T,
  /// the fibre is e_C rotated towards e_L by the helix angle, the sheet is e_T rotated about f by
  /// the sheet angle (degrees). Empty where a gradient vanishes or e_L is normal to the wall.
  std::optional<FibreFrame> rotated_frame(const Point3 &grad_transmural, const Point3 &grad_longitudinal,
                                          double helix, double sheet);

  /// Land et al. 2015 (Proc R Soc A 471:20150641), problem 3: on the truncated ellipsoid with
  /// endocardium (r_s, r_l) and epicardium (r_s + w_s, r_l + w_l), the point's transmural
  /// parameter t solves ρ²/r_s(t)² + z²/r_l(t)² = 1, and the fibre is cos α ê_v + sin α ê_u on the
  /// parametric tangents (u meridional, v circumferential), α = helix_endo + (helix_epi - helix_endo) t.
  FibreFrame land_ellipsoid_frame(const Point3 &x, double r_s, double r_l, double w_s, double w_l,
                                  double helix_endo, double helix_epi);
  /// The coordinates of that rule: the transmural parameter t in [0, 1] and the meridional
  /// parameter u in [-π, 0] (apex -π), so that the rule is rotated_frame(∇t, ∇u, α(t), 0).
  std::pair<double, double> land_ellipsoid_coordinates(const Point3 &x, double r_s, double r_l, double w_s, double w_l);
  /// The same with the benchmark's values [mm, degrees]: r_s 7, r_l 17, a 3 mm wall, helix +90°
  /// at the endocardium to −90° at the epicardium. Preprocessing writes it at the vertices, the
  /// solid may evaluate it at its quadrature points.
  inline FibreFrame land_ellipsoid_frame(const Point3 &x_mm)
  {
    return land_ellipsoid_frame(x_mm, 7, 17, 3, 3, 90, -90);
  }

  /// The per-vertex fields that let a solver evaluate a rule anywhere (FibreField): the
  /// transmural coordinate (-1 outside the rule's region), the longitudinal one, and the helix
  /// and sheet angles [degrees], all arguments of rotated_frame.
  inline constexpr const char *fibre_rule_fields[4] = {"transmural", "longitudinal", "helix", "sheet"};

  /// Angle (degrees) of f from the circumferential direction e_C towards e_L, both as above.
  double helix_angle(const Point3 &f, const Point3 &e_circumferential, const Point3 &e_longitudinal);

  /// The reference paper's buffer: c_buf = (1 - cos(π min(ψ, ψ_th) / ψ_th)) / 2.
  double buffer_function(double psi, double psi_threshold);
} // namespace heart
