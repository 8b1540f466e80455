#pragma once

#include "signed_distance.h"
#include "tet_mesh.h"

#include <string>
#include <vector>

namespace heart
{
  /// A valve surface in the case folder (reference paper appendix D): the triangulated surface
  /// in its reference configuration and the same vertices in the opposite one.
  struct ValveSurface
  {
    std::string                              name;
    std::vector<Point3>                      reference, other;
    std::vector<std::array<unsigned int, 3>> triangles;
    bool                                     open_in_reference = false;
  };

  /// A valve as the fluid uses it: its closed configuration Γ^closed and the displacement d_k
  /// from there to the open one (per vertex), so that Γ(c) = Γ^closed + c d_k.
  struct CaseValve
  {
    std::string         name;
    TriangleSurface     closed;
    std::vector<Point3> opening;
  };

  /// A sphere inside a chamber, for its mean pressure (reference paper figure 7c) [m].
  struct CaseControlVolume
  {
    std::string name;
    Point3      centre;
    double      radius;
  };

  /// A triangulated surface as VTU (ASCII), with a displacement as point data if one is given.
  void write_surface_vtu(const std::vector<Point3> &vertices, const std::vector<std::array<unsigned int, 3>> &triangles,
                         const std::vector<Point3> &displacement, const std::string &file);
  /// Writes valve_<name>.vtu (the reference configuration, the displacement to the other as
  /// point data) for each valve, and valves.csv, which lists them.
  void write_case_valves(const std::string &folder, const std::vector<ValveSurface> &valves);
  /// Writes control_volumes.csv.
  void write_control_volumes(const std::string &folder, const std::vector<CaseControlVolume> &volumes);

  /// The valves of a case folder (none without valves.csv). A malformed file is an InputError
  /// naming it.
  std::vector<CaseValve> read_case_valves(const std::string &folder);
  /// The control volumes of a case folder (none without control_volumes.csv).
  std::vector<CaseControlVolume> read_control_volumes(const std::string &folder);
} // namespace heart
