#include "mechanics_link.h"

#include "dealii_mesh.h"
#include "electromechanics.h"
#include "errors.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace heart::ep
{
  MechanicsLink::MechanicsLink(const RunContext &context, const ForceGeneration &force, const Monodomain &monodomain,
                               const std::vector<unsigned int> &solid_vertex)
    : link(std::make_unique<coupling::Coupling>(context.coupling_settings()))
    , n_local_vertices(monodomain.local_vertices().size())
  {
    const TetMesh          &lv       = monodomain.case_mesh();
    const auto             &local    = monodomain.local_vertices();
    const dealii::IndexSet &relevant = force.relevant_nodes();
    const dealii::IndexSet &owned    = force.owned_nodes();
    mesh_vertex                      = vertex_of_dof(force.dofs(), lv, relevant);
    std::vector<coupling::Point> points;
    std::vector<char>            is_owned;
    std::vector<long>            ids;
    for (std::size_t k = 0; k < mesh_vertex.size(); ++k)
    {
      const auto dof = relevant.nth_index_in_set(k);
      const auto &x  = lv.points[mesh_vertex[k]];
      points.push_back({{x[0], x[1], x[2]}});
      is_owned.push_back(owned.is_element(dof));
      owned_index.push_back(owned.is_element(dof) ? long(owned.index_within_set(dof)) : -1);
      ids.push_back(solid_vertex[mesh_vertex[k]]);
      const auto at = std::lower_bound(local.begin(), local.end(), mesh_vertex[k]);
      local_index.push_back(at != local.end() && *at == mesh_vertex[k] ? long(at - local.begin()) : -1);
    }
    // The P1 nodes of this rank (owned and ghost) hold every vertex of its cells.
    if (std::count_if(local_index.begin(), local_index.end(), [](long i) { return i >= 0; }) != long(local.size()))
      throw RunError("ep_solver: the coupling vertices do not cover the vertices of this rank's cells");
    double shortest = std::numeric_limits<double>::max();
    for (const auto &cell : lv.cells)
      for (unsigned int a = 0; a < 4; ++a)
        for (unsigned int b = a + 1; b < 4; ++b)
        {
          const auto &p = lv.points[cell[a]], &q = lv.points[cell[b]];
          shortest      = std::min(shortest, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
        }
    link->add_mesh("lv", points, is_owned, ids, shortest);
    for (const auto &c : coupling::electromechanics_channels())
      link->add_channel(c);
    link->initialize();
  }

  void MechanicsLink::receive_displacement(long step, Monodomain &monodomain)
  {
    std::vector<double> values;
    link->receive("d", step, 0, values);
    std::vector<double> d(3 * n_local_vertices);
    for (std::size_t k = 0; k < mesh_vertex.size(); ++k)
      if (local_index[k] >= 0)
        for (unsigned int c = 0; c < 3; ++c)
          d[3 * local_index[k] + c] = values[3 * k + c];
    monodomain.set_displacement(d);
  }

  void MechanicsLink::send_tension(long step, const ForceGeneration &force)
  {
    std::vector<double> values(2 * mesh_vertex.size(), 0.0);
    for (std::size_t k = 0; k < mesh_vertex.size(); ++k)
      if (owned_index[k] >= 0)
      {
        values[2 * k]     = force.tension()[owned_index[k]];
        values[2 * k + 1] = force.stiffness()[owned_index[k]];
      }
    link->send("T_act", step, 0, values);
  }

  std::vector<coupling::ReplayDifference> MechanicsLink::finish()
  {
    return link->finish();
  }
} // namespace heart::ep
