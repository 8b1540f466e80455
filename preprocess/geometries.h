#pragma once

#include "case_valves.h"
#include "gmsh_model.h"
#include "tet_mesh.h"

#include <string>
#include <vector>

namespace heart
{
  /// A valve's place: the orifice disc it closes (centre, unit axis along the forward flow,
  /// radius), all in m.
  struct ValvePlacement
  {
    std::string name;
    Point3      centre, axis;
    double      radius;
    bool        open_in_reference;
  };

  /// What every generator returns: the tagged mesh of all subdomains (fluid and solid) and the
  /// places that later preprocessing steps need.
  struct Geometry
  {
    TetMesh                     mesh;
    std::vector<CaseControlVolume> control_volumes;
    std::vector<ValvePlacement> valves;
    /// Long axis of the ventricle (apex to base, unit) and the base-plane centre, if there is one.
    Point3 lv_axis{0, 0, 1}, lv_base_centre{0, 0, 0};
  };

  /// The idealised left heart (docs/geometry.md). Lengths in mm; the LV's long axis is z, the
  /// base plane is z = lv_base_height, the ellipsoids are centred at the origin.
  struct LeftHeartDimensions
  {
    double lv_endo_radius = 27.5, lv_endo_length = 62, lv_wall = 10, lv_base_height = 14;
    double ring_thickness = 4;
    double mitral_radius = 11.5, aortic_radius = 12.5, orifice_gap = 3.5;
    double la_semi_axes[3] = {20, 24, 18};
    double la_wall = 2.5, la_clearance = 3;
    double pv_radius = 5, pv_length = 10;
    unsigned int n_pv = 4;
    double aa_wall = 2, aa_length = 40;
  };
  Geometry left_heart(const LeftHeartDimensions &d, double h, double h_valves);

  /// A truncated prolate-ellipsoid ventricle: endocardium r_s, r_l; epicardium r_s + wall_s,
  /// r_l + wall_l; base plane z = base. Land 2015 problems 2 and 3 use 7/17, 3/3, base 5 mm.
  struct EllipsoidDimensions
  {
    double endo_radius = 27.5, endo_length = 62, wall_radial = 10, wall_apical = 10, base = 14;
  };
  Geometry truncated_ellipsoid(const EllipsoidDimensions &d, double h);

  /// Axis-aligned box of solid LV material; faces in the sections get their ids, the rest is
  /// epicardium (free surface). Lengths in mm.
  Geometry box(const Point3 &lower, const Point3 &upper, double h,
               const std::vector<BoundarySection> &sections);

  /// Straight tube along z of inner radius r and length L, with a wall of thickness `wall`
  /// (none if 0, for a rigid pipe). Inlet z = 0, outlet z = L. Lengths in mm. With
  /// valve_position in (0, 1), a closed valve "valve" across the lumen at that fraction of the
  /// length, and control volumes "upstream" and "downstream" two radii either side of it.
  Geometry tube(double length, double radius, double wall, double h, double valve_position = 0);

  /// Schäfer & Turek 1996, case 3D-1Z: channel 2.5 x 0.41 x 0.41 m along x with a circular
  /// cylinder (D = 0.1 m, centre (0.5, 0.2)) spanning z. Inlet x = 0, outlet x = 2.5 m. The edge
  /// length is h_obstacle within 150 mm of the cylinder's centre. Lengths in mm.
  Geometry dfg_channel(double h, double h_obstacle);
} // namespace heart
