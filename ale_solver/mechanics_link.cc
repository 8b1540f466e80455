#include "mechanics_link.h"

#include "fluid_domain.h"

namespace heart::ale
{
  namespace
  {
    std::vector<coupling::Point> points_of(const std::vector<dealii::Point<3>> &x)
    {
      std::vector<coupling::Point> out;
      for (const auto &p : x)
        out.push_back({{p[0], p[1], p[2]}});
      return out;
    }
  } // namespace

  MechanicsLink::MechanicsLink(coupling::Coupling &coupling, MeshLifting &l)
    : link(coupling), lifting(l)
  {
    const double                 h   = lifting.shortest_edge();
    const std::vector<long>      sigma(lifting.wall_ids().begin(), lifting.wall_ids().end());
    const std::vector<long>      fluid(lifting.local_ids().begin(), lifting.local_ids().end());
    // The wall vertices are those whose DoFs this rank owns: each is declared once.
    link.add_mesh("sigma", points_of(lifting.wall_points()), std::vector<char>(sigma.size(), 1), sigma, h);
    link.add_mesh("fluid", points_of(lifting.local_points()), lifting.local_owned(), fluid, h);
    for (const auto &c : coupling::fluid_domain_channels())
      link.add_channel(c);
  }

  void MechanicsLink::receive_wall(long step)
  {
    std::vector<double> values;
    link.receive("d_Sigma", step, 0, values);
    lifting.set_wall_displacement(values);
  }

  void MechanicsLink::send_lifting(long step) { link.send("d_ALE", step, 0, lifting.displacement_at_local_vertices()); }
} // namespace heart::ale
