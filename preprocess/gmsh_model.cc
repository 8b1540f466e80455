#include "gmsh_model.h"

#include "errors.h"
#include "mesh_tags.h"

#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace heart
{
  GmshModel::GmshModel(const std::string &name)
  {
    gmsh::initialize();
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::model::add(name);
  }

  GmshModel::~GmshModel() { gmsh::finalize(); }

  void GmshModel::add(const occ::Shape &shape, unsigned int material, const std::string &what)
  {
    bool any = false;
    for (const auto &[dim, tag] : shape)
      if (dim == 3)
        volumes.emplace_back(tag, material), any = true;
    if (!any)
      throw InputError("geometry: the " + what + " is empty; check its dimensions");
  }

  void GmshModel::fragment()
  {
    gmsh::vectorpair objects;
    for (const auto &[tag, material] : volumes)
      objects.emplace_back(3, tag);
    // Construction leftovers (tools kept by copies) must not be meshed with the tagged volumes.
    gmsh::vectorpair all, leftovers;
    gmsh::model::occ::getEntities(all, 3);
    for (const auto &entity : all)
      if (std::find(objects.begin(), objects.end(), entity) == objects.end())
        leftovers.push_back(entity);
    gmsh::model::occ::remove(leftovers, true);
    if (objects.size() == 1) // nothing to make conforming, and gmsh refuses a lone fragment
    {
      gmsh::model::occ::synchronize();
      return;
    }
    gmsh::vectorpair                 out;
    std::vector<gmsh::vectorpair>    map;
    gmsh::model::occ::fragment(objects, {}, out, map);
    gmsh::model::occ::synchronize();
    // The inputs were disjoint, so each output volume comes from exactly one input; an output
    // listed under two inputs means two tagged volumes overlap, which is a geometry error.
    std::map<int, unsigned int> material_of;
    for (std::size_t i = 0; i < volumes.size(); ++i)
      for (const auto &[dim, tag] : map[i])
        if (dim == 3 && !material_of.emplace(tag, volumes[i].second).second &&
            material_of[tag] != volumes[i].second)
          throw InputError("geometry: the subdomains " + std::to_string(material_of[tag]) + " and " +
                           std::to_string(volumes[i].second) +
                           " overlap; change the dimensions so that the chambers do not intersect");
    volumes.assign(material_of.begin(), material_of.end());
  }

  void GmshModel::set_size(double h, const std::vector<Point3> &centres, double radius, double h_local)
  {
    gmsh::option::setNumber("Mesh.MeshSizeMax", h);
    gmsh::option::setNumber("Mesh.MeshSizeMin", centres.empty() ? 0.5 * h : 0.5 * std::min(h, h_local));
    gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 12); // elements per 2π of curvature
    if (centres.empty())
      return;
    std::vector<int> balls;
    for (const Point3 &c : centres)
    {
      const int ball = gmsh::model::mesh::field::add("Ball");
      gmsh::model::mesh::field::setNumber(ball, "XCenter", c[0]);
      gmsh::model::mesh::field::setNumber(ball, "YCenter", c[1]);
      gmsh::model::mesh::field::setNumber(ball, "ZCenter", c[2]);
      gmsh::model::mesh::field::setNumber(ball, "Radius", radius);
      gmsh::model::mesh::field::setNumber(ball, "Thickness", radius);
      gmsh::model::mesh::field::setNumber(ball, "VIn", h_local);
      gmsh::model::mesh::field::setNumber(ball, "VOut", h);
      balls.push_back(ball);
    }
    const int min = gmsh::model::mesh::field::add("Min");
    gmsh::model::mesh::field::setNumbers(min, "FieldsList", std::vector<double>(balls.begin(), balls.end()));
    gmsh::model::mesh::field::setAsBackgroundMesh(min);
  }

  unsigned int GmshModel::default_rule(const std::vector<Point3> &, bool fluid)
  {
    return fluid ? tags::sigma : tags::epicardium;
  }

  unsigned int GmshModel::surface_id(int surface, const std::vector<BoundarySection> &sections,
                                     const SurfaceRule &rule) const
  {
    std::vector<int> up, down;
    gmsh::model::getAdjacencies(2, surface, up, down);
    std::vector<unsigned int> materials;
    for (int v : up)
      for (const auto &[tag, material] : volumes)
        if (tag == v)
          materials.push_back(material);
    if (materials.size() == 2)
      return tags::is_fluid(materials[0]) != tags::is_fluid(materials[1]) ? tags::sigma : tags::unassigned;
    if (materials.size() != 1)
      throw RunError("geometry: surface " + std::to_string(surface) + " bounds " +
                     std::to_string(materials.size()) + " tagged volumes");
    const bool fluid = tags::is_fluid(materials[0]);
    // A surface lies in a section when all its mesh nodes are in the section's plane, within
    // its radius (gmsh's bounding boxes of curved OCC faces are too loose for this test).
    std::vector<std::size_t> nodes;
    std::vector<double>      coords, parametric;
    gmsh::model::mesh::getNodes(nodes, coords, parametric, 2, surface, true, false);
    for (const BoundarySection &s : sections)
    {
      bool inside = !nodes.empty();
      for (std::size_t i = 0; i < nodes.size() && inside; ++i)
      {
        double normal = 0, squared = 0;
        for (int d = 0; d < 3; ++d)
        {
          const double x = coords[3 * i + d] - s.point[d];
          normal += x * s.normal[d];
          squared += x * x;
        }
        inside = std::abs(normal) < 1e-6 * s.radius && squared - normal * normal <= s.radius * s.radius * (1 + 1e-9);
      }
      if (inside)
        return fluid ? s.fluid_id : s.solid_id;
    }
    std::vector<Point3> points(nodes.size());
    for (std::size_t i = 0; i < nodes.size(); ++i)
      points[i] = {coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]};
    return rule(points, fluid);
  }

  TetMesh GmshModel::mesh(const std::vector<BoundarySection> &sections, const SurfaceRule &rule)
  {
    gmsh::option::setNumber("Mesh.Algorithm3D", 1); // Delaunay: robust on curved thin walls
    gmsh::option::setNumber("Mesh.Optimize", 1);
    gmsh::model::mesh::generate(3);

    TetMesh    mesh;
    const auto index = read_gmsh_nodes(mesh.points);
    for (const auto &[volume, material] : volumes)
    {
      std::vector<std::size_t> elements, nodes;
      gmsh::model::mesh::getElementsByType(4, elements, nodes, volume);
      for (std::size_t e = 0; e < elements.size(); ++e)
      {
        std::array<unsigned int, 4> cell;
        for (int i = 0; i < 4; ++i)
          cell[i] = index.at(nodes[4 * e + i]);
        mesh.cells.push_back(cell);
        mesh.materials.push_back(material);
        // gmsh orients tetrahedra positively, but an inverted one must not slip through.
        if (signed_volume(mesh, mesh.cells.size() - 1) < 0)
          std::swap(mesh.cells.back()[0], mesh.cells.back()[1]);
      }
    }
    gmsh::vectorpair surfaces;
    gmsh::model::getEntities(surfaces, 2);
    for (const auto &[dim, surface] : surfaces)
    {
      const unsigned int id = surface_id(surface, sections, rule);
      if (id == tags::unassigned)
        continue;
      std::vector<std::size_t> elements, nodes;
      gmsh::model::mesh::getElementsByType(2, elements, nodes, surface);
      for (std::size_t e = 0; e < elements.size(); ++e)
      {
        mesh.faces.push_back({index.at(nodes[3 * e]), index.at(nodes[3 * e + 1]), index.at(nodes[3 * e + 2])});
        mesh.face_ids.push_back(id);
      }
    }
    mesh.scale(1e-3);
    return mesh;
  }
} // namespace heart
