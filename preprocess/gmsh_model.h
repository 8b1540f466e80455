#pragma once

#include "occ_shapes.h"
#include "tet_mesh.h"

#include <functional>
#include <string>
#include <vector>

namespace heart
{
  /// A planar section of the boundary (a vessel cut, a clamped face): every boundary surface
  /// lying in this plane (and within `radius` of `point`) gets the solid or fluid id.
  struct BoundarySection
  {
    Point3       point, normal;
    double       radius;
    unsigned int solid_id, fluid_id;
  };

  /// One gmsh session building a tagged OpenCASCADE model, in millimetres, and its mesh.
  /// The volumes are given already disjoint; fragment() makes them conforming, so every surface
  /// between two volumes is meshed once and the fluid and solid meshes share Σ exactly.
  class GmshModel
  {
  public:
    explicit GmshModel(const std::string &name);
    ~GmshModel();
    GmshModel(const GmshModel &) = delete;
    GmshModel &operator=(const GmshModel &) = delete;

    /// Tags the volumes of a shape with a material id; call before fragment(). An empty shape
    /// is an error naming `what`.
    void add(const occ::Shape &shape, unsigned int material, const std::string &what);
    /// Fragments all added volumes together and synchronises the model.
    void fragment();

    /// Mesh size: h everywhere, h_local within `radius` of each refinement centre.
    void set_size(double h, const std::vector<Point3> &centres = {}, double radius = 0, double h_local = 0);

    /// Tags an outer surface that is in no section, from its mesh nodes (mm) and its side.
    using SurfaceRule = std::function<unsigned int(const std::vector<Point3> &nodes, bool fluid)>;

    /// Meshes (3D, optimised) and returns the tagged tetrahedra in metres. Outer surfaces get the
    /// id of the section they lie in, else the rule's; surfaces between a fluid and a solid volume
    /// get tags::sigma; surfaces between volumes of one kind are interior and not written.
    TetMesh mesh(const std::vector<BoundarySection> &sections, const SurfaceRule &rule = default_rule);

    /// Outer solid surfaces are epicardium, outer fluid surfaces are rigid walls (Σ).
    static unsigned int default_rule(const std::vector<Point3> &nodes, bool fluid);

  private:
    unsigned int surface_id(int surface, const std::vector<BoundarySection> &sections,
                            const SurfaceRule &rule) const;

    std::vector<std::pair<int, unsigned int>> volumes; ///< (occ tag, material) after fragment()
  };
} // namespace heart
