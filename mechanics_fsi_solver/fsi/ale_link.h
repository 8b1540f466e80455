#pragma once

#include "coupling.h"
#include "fluid_dynamics.h"

#include <deal.II/base/tensor.h>
#include <deal.II/lac/petsc_vector.h>

#include <vector>

namespace heart::mechanics
{
  /// mechanics_fsi_solver's end of the coupling with ale_solver (the staggered step of
  /// docs/architecture.md): sends the wall displacement d^n at the fluid's Σ vertices whose
  /// velocity DoFs this rank owns, and receives d_ALE^{n+1} at the vertices of its fluid cells.
  /// Nothing is gathered: each rank declares its own vertices. It declares its meshes and
  /// channels on the program's coupling, which the caller initializes and finishes.
  class AleLink
  {
  public:
    AleLink(coupling::Coupling &link, const FluidDynamics &fluid, unsigned int sigma);
    /// d at the owned Σ vertices from a fluid-layout vector holding it at their velocity DoFs
    /// (FsiSystem::wall_at_fluid); `step` 0 is the initial state.
    void send_wall(long step, const dealii::PETScWrappers::MPI::Vector &wall);
    /// d_ALE of step `step` at every cell vertex of the fluid (cell k, vertex v at 4k + v).
    std::vector<dealii::Tensor<1, 3>> receive_lifting(long step);

  private:
    coupling::Coupling        &link;
    std::vector<PetscInt>      wall_dofs;   ///< the first velocity DoF of each owned Σ vertex
    std::vector<unsigned int>  cell_vertex; ///< for 4k + v, its place in the local vertex list
  };
} // namespace heart::mechanics
