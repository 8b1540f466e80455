#include "ep_link.h"

#include "electromechanics.h"
#include "mesh_tags.h"

#include <limits>

namespace heart::mechanics
{
  EpLink::EpLink(coupling::Coupling &coupling, const SolidMechanics &s)
    : solid(s), link(coupling)
  {
    // A vertex of an LV cell of any rank (set-up only: every rank holds the serial mesh here), so
    // that the rank owning its DoFs lists it even where its own cells there are not LV.
    const TetMesh &mesh = solid.reference_mesh();
    std::vector<char> lv(mesh.points.size(), 0);
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      if (mesh.materials[c] == tags::solid_lv)
        for (const auto v : mesh.cells[c])
          lv[v] = 1;
    const std::vector<unsigned int> &local     = solid.local_vertices();
    const std::vector<char>          owned_all = solid.owned_local_vertices();
    std::vector<char>                owned;
    std::vector<coupling::Point> points;
    std::vector<long>            ids;
    double                       shortest = std::numeric_limits<double>::max();
    for (std::size_t k = 0; k < local.size(); ++k)
      if (lv[local[k]])
      {
        vertices.push_back(local[k]);
        slot.push_back(k);
        owned.push_back(owned_all[k]);
        const auto &x = mesh.points[local[k]];
        points.push_back({{x[0], x[1], x[2]}});
        ids.push_back(local[k]);
      }
    // The smallest LV edge sets the matching tolerance.
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      if (mesh.materials[c] == tags::solid_lv)
        for (unsigned int a = 0; a < 4; ++a)
          for (unsigned int b = a + 1; b < 4; ++b)
          {
            const auto &p = mesh.points[mesh.cells[c][a]], &q = mesh.points[mesh.cells[c][b]];
            shortest = std::min(shortest, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
          }
    link.add_mesh("lv", points, owned, ids, shortest);
    for (const auto &c : coupling::electromechanics_channels())
      link.add_channel(c);
    tension.assign(local.size(), 0.0);
    stiffness.assign(local.size(), 0.0);
  }

  void EpLink::send_displacement(long step)
  {
    link.send("d", step, 0, solid.displacement_at(vertices));
  }

  void EpLink::receive_tension(long step, SolidMechanics &target)
  {
    std::vector<double> values;
    link.receive("T_act", step, 0, values);
    for (std::size_t k = 0; k < vertices.size(); ++k)
    {
      tension[slot[k]]   = values[2 * k];
      stiffness[slot[k]] = values[2 * k + 1];
    }
    target.set_active_tension(tension, stiffness);
  }
} // namespace heart::mechanics
