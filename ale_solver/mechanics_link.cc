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
    const double                  h = lifting.shortest_edge();
    std::vector<unsigned int>     ids;
    std::vector<dealii::Point<3>> x;
    std::vector<char>             owned;
    // The wall vertices are those whose DoFs this rank owns: each is declared once.
    lifting.wall_vertices(ids, x);
    link.add_mesh("sigma", points_of(x), std::vector<char>(ids.size(), 1), std::vector<long>(ids.begin(), ids.end()), h);
    lifting.local_vertices(ids, x, owned);
    link.add_mesh("fluid", points_of(x), owned, std::vector<long>(ids.begin(), ids.end()), h);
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
