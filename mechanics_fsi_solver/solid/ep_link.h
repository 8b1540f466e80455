#pragma once

#include "coupling.h"
#include "program.h"
#include "solid_mechanics.h"

#include <vector>

namespace heart::mechanics
{
  /// mechanics_fsi_solver's end of the electromechanical coupling (docs/architecture.md, the staggered step): sends the
  /// displacement d^n of the LV vertices to ep_solver and receives T_act^{n+1} and K_act^{n+1}.
  /// Each rank lists the LV vertices of its own cells, owned where it owns their DoFs, so that
  /// no field is ever gathered. It declares its mesh and channels on the program's coupling,
  /// which the caller initializes and finishes.
  class EpLink
  {
  public:
    EpLink(coupling::Coupling &link, const SolidMechanics &solid);
    /// d at the LV vertices, tagged with the step whose end it is (0: the initial state).
    void send_displacement(long step);
    /// T_act and K_act of step `step` into the solid (vertices of other subdomains get 0).
    void receive_tension(long step, SolidMechanics &solid);

  private:
    const SolidMechanics                 &solid;
    coupling::Coupling                   &link;
    std::vector<unsigned int>             vertices; ///< mesh vertices of the LV, local to this rank
    std::vector<std::size_t>              slot; ///< per coupling vertex: its entry in the solid's local vertices
    std::vector<double>                   tension, stiffness; ///< per local vertex of the solid
  };
} // namespace heart::mechanics
