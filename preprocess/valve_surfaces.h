#pragma once

#include "geometries.h"

#include <string>

namespace heart
{
  /// A valve as the RIIS method needs it (reference paper appendix D): a triangulated surface in
  /// its reference configuration and the same vertices in the opposite configuration; the
  /// displacement between them is d_k = other - reference.
  struct ValveSurface
  {
    std::string                              name;
    std::vector<Point3>                      reference, other;
    std::vector<std::array<unsigned int, 3>> triangles;
  };

  /// Closed: an annulus in the orifice plane from 5% of the radius to the rim (the central hole is
  /// far inside the smoothing band ε of the method). Open: each radial line of leaflet tilts about
  /// the rim, keeping its length, until its tip is at `open_radius_ratio` of the radius, downstream
  /// along the axis (a frustum). Same vertices and triangles in both; a polar grid.
  ValveSurface make_valve(const ValvePlacement &valve, double open_radius_ratio, double h);

  /// VTU surface with the displacement to the other configuration as point data.
  void write_valve_vtu(const ValveSurface &valve, const std::string &file);
} // namespace heart
