#pragma once

#include "case_valves.h"
#include "geometries.h"

#include <string>

namespace heart
{
  /// Closed: an annulus in the orifice plane from 5% of the radius to the rim (the central hole is
  /// far inside the smoothing band ε of the method). Open: each radial line of leaflet tilts about
  /// the rim, keeping its length, until its tip is at `open_radius_ratio` of the radius, downstream
  /// along the axis (a frustum). Same vertices and triangles in both; a polar grid.
  ValveSurface make_valve(const ValvePlacement &valve, double open_radius_ratio, double h);
} // namespace heart
