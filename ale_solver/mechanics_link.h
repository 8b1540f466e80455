#pragma once

#include "coupling.h"
#include "mesh_lifting.h"

#include <vector>

namespace heart::ale
{
  /// ale_solver's end of the coupling with mechanics_fsi_solver (docs/architecture.md, the
  /// staggered step): receives the wall displacement d^n at the fluid vertices on Σ and sends
  /// d_ALE^{n+1} at every fluid vertex. Each rank declares the vertices of its own cells, so
  /// that no field is ever gathered. It declares its meshes and channels on the program's
  /// coupling, which the caller initializes and finishes.
  class MechanicsLink
  {
  public:
    MechanicsLink(coupling::Coupling &link, MeshLifting &lifting);
    /// d^n (the end of mechanics' step `step`, 0: the initial state) into the lifting's wall.
    void receive_wall(long step);
    /// d_ALE of step `step`.
    void send_lifting(long step);

  private:
    coupling::Coupling &link;
    MeshLifting        &lifting;
  };
} // namespace heart::ale
