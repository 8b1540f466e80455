#include "fsi_interface.h"

#include "errors.h"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

namespace heart::mechanics
{
  namespace
  {
    /// The first DoF of every rank's contiguous owned range, checked against the counts.
    std::vector<PetscInt> starts(const dealii::IndexSet &owned, MPI_Comm comm, const char *block)
    {
      if (!owned.is_contiguous())
        throw RunError(std::string("fsi: the ") + block + " DoFs of a rank are not contiguous");
      const std::vector<PetscInt> counts = dealii::Utilities::MPI::all_gather(comm, PetscInt(owned.n_elements()));
      std::vector<PetscInt>       out(counts.size(), 0);
      std::partial_sum(counts.begin(), counts.end() - 1, out.begin() + 1);
      const int rank = dealii::Utilities::MPI::this_mpi_process(comm);
      if (owned.n_elements() > 0 && PetscInt(owned.nth_index_in_set(0)) != out[rank])
        throw RunError(std::string("fsi: the ") + block + " DoFs are not numbered rank after rank");
      return out;
    }
  } // namespace

  FsiInterface::FsiInterface(const SimplexSpace &fluid, const std::vector<dealii::types::global_dof_index> &fluid_cell_dofs,
                             const SimplexSpace &solid, const std::vector<dealii::types::global_dof_index> &solid_cell_dofs,
                             const std::vector<PetscInt> &solid_fixed, unsigned int sigma, double dt)
  {
    number_rows(fluid, solid);
    // The twins, on the serial meshes every rank holds from the set-up; a case that does not
    // conform at Σ is refused here, naming where.
    const auto twin_of = check_conforming(fluid.mesh().mesh(), "fluid.msh", solid.mesh().mesh(), "solid.msh", sigma, 1e-9);
    n_twins            = twin_of.size();
    const std::map<PetscInt, PetscInt> injection =
      place_fluid_cells(fluid, fluid_cell_dofs, twin_of, twin_dofs(solid, twin_of, solid_fixed), dt);
    solid_place.segment = 1;
    for (const auto g : solid_cell_dofs)
      solid_place.dofs.push_back(solid_row(PetscInt(g)));
    check_petsc(MatCreateAIJ(fluid.comm(), n_fluid, n_solid, fluid.n_dofs(), solid.n_dofs(), 1, nullptr, 1, nullptr, &twin),
                "MatCreateAIJ");
    for (const auto &[f, s] : injection)
      check_petsc(MatSetValue(twin, f, s, 1.0, INSERT_VALUES), "MatSetValue");
    check_petsc(MatAssemblyBegin(twin, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
    check_petsc(MatAssemblyEnd(twin, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  }

  void FsiInterface::number_rows(const SimplexSpace &fluid, const SimplexSpace &solid)
  {
    const MPI_Comm comm = fluid.comm();
    my_rank             = dealii::Utilities::MPI::this_mpi_process(comm);
    n_fluid             = PetscInt(fluid.owned().n_elements());
    n_solid             = PetscInt(solid.owned().n_elements());
    fluid_start         = starts(fluid.owned(), comm, "fluid");
    solid_start         = starts(solid.owned(), comm, "solid");
    fluid_count         = dealii::Utilities::MPI::all_gather(comm, n_fluid);
    const std::vector<PetscInt> rows = dealii::Utilities::MPI::all_gather(comm, n_fluid + n_solid);
    row_start.assign(rows.size(), 0);
    std::partial_sum(rows.begin(), rows.end() - 1, row_start.begin() + 1);
    first = row_start[my_rank];
    owned_rows.set_size(fluid.n_dofs() + solid.n_dofs());
    owned_rows.add_range(first, first + n_fluid + n_solid);
  }

  std::size_t FsiInterface::owner(const std::vector<PetscInt> &start, PetscInt g)
  {
    return std::size_t(std::upper_bound(start.begin(), start.end(), g) - start.begin() - 1);
  }

  dealii::types::global_dof_index FsiInterface::fluid_row(PetscInt g) const
  {
    const std::size_t r = owner(fluid_start, g);
    return dealii::types::global_dof_index(row_start[r] + g - fluid_start[r]);
  }

  dealii::types::global_dof_index FsiInterface::solid_row(PetscInt g) const
  {
    const std::size_t r = owner(solid_start, g);
    return dealii::types::global_dof_index(row_start[r] + fluid_count[r] + g - solid_start[r]);
  }

  FsiInterface::TwinDofs FsiInterface::twin_dofs(const SimplexSpace &solid, const std::unordered_map<unsigned int, unsigned int> &twin_of,
                                                 const std::vector<PetscInt> &solid_fixed)
  {
    // Each rank knows the DoFs of its own solid vertices only: the ranks that own a twin's
    // DoFs tell the others (Σ only, at the set-up).
    const TetMesh         &sm = solid.mesh().mesh();
    std::set<unsigned int> twins;
    for (const auto &[f, s] : twin_of)
      twins.insert(s);
    const std::set<PetscInt>              clamped(solid_fixed.begin(), solid_fixed.end());
    std::vector<std::array<long long, 3>> mine; // solid vertex, its first DoF, clamped
    std::set<unsigned int>                seen;
    for (const auto &cell : solid.dofs().active_cell_iterators())
      if (cell->is_locally_owned())
        for (unsigned int v = 0; v < 4; ++v)
        {
          const unsigned int s   = sm.cells[cell->id().get_coarse_cell_id()][v];
          const auto         dof = cell->vertex_dof_index(v, 0);
          if (twins.count(s) && solid.owned().is_element(dof) && seen.insert(s).second)
            mine.push_back({{s, (long long)dof, clamped.count(PetscInt(dof)) ? 1 : 0}});
        }
    TwinDofs out;
    for (const auto &part : dealii::Utilities::MPI::all_gather(solid.comm(), mine))
      for (const auto &[s, dof, fixed] : part)
        out[unsigned(s)] = {PetscInt(dof), fixed != 0};
    return out;
  }

  std::map<PetscInt, PetscInt> FsiInterface::place_fluid_cells(const SimplexSpace                                  &fluid,
                                                               const std::vector<dealii::types::global_dof_index> &cell_dofs,
                                                               const std::unordered_map<unsigned int, unsigned int> &twin_of,
                                                               const TwinDofs &solid_dof, double dt)
  {
    // Each condensed velocity DoF is its twin's displacement DoF, and its column carries
    // 1 / Δt (u_Σ = (d - d^n) / Δt). A clamped twin has d = 0: its fluid DoF keeps its
    // no-slip row.
    const TetMesh &fm = fluid.mesh().mesh();
    fluid_place.dofs.resize(cell_dofs.size());
    fluid_place.column_factor.assign(cell_dofs.size(), 1.0);
    std::vector<dealii::types::global_dof_index> local(16);
    std::set<PetscInt>                           condensed;
    std::map<PetscInt, PetscInt>                 injection; // owned fluid Σ velocity DoF -> solid DoF
    std::size_t                                  at = 0;
    for (const auto &cell : fluid.dofs().active_cell_iterators())
      if (cell->is_locally_owned())
      {
        cell->get_dof_indices(local);
        for (unsigned int i = 0; i < 16; ++i, ++at)
        {
          if (at >= cell_dofs.size() || cell_dofs[at] != local[i])
            throw RunError("fsi: the fluid's cell DoFs are not in the order of its DoF handler");
          const unsigned int v = i / 4, c = i % 4;
          const auto         twin = twin_of.find(fm.cells[cell->id().get_coarse_cell_id()][v]);
          fluid_place.dofs[at]    = fluid_row(PetscInt(local[i]));
          if (c == 3 || twin == twin_of.end())
            continue;
          const auto [d0, fixed] = solid_dof.at(twin->second);
          const bool owned_here  = fluid.owned().is_element(local[i]);
          if (owned_here)
            injection[PetscInt(local[i])] = d0 + PetscInt(c);
          if (fixed)
            continue;
          fluid_place.dofs[at]          = solid_row(d0 + PetscInt(c));
          fluid_place.column_factor[at] = 1 / dt;
          if (owned_here)
            condensed.insert(PetscInt(local[i]));
        }
      }
    for (const PetscInt g : condensed)
    {
      condensed_fluid.push_back(g);
      condensed_system.push_back(fluid_row(g));
    }
    return injection;
  }

  FsiInterface::~FsiInterface()
  {
    if (twin)
      MatDestroy(&twin);
  }

  std::vector<PetscInt> FsiInterface::fixed_rows(const std::vector<PetscInt> &fluid_dirichlet,
                                                 const std::vector<PetscInt> &solid_fixed) const
  {
    std::set<PetscInt> rows(condensed_system.begin(), condensed_system.end());
    for (const PetscInt g : fluid_dirichlet)
      rows.insert(first + g - fluid_start[my_rank]);
    for (const PetscInt g : solid_fixed)
      rows.insert(first + n_fluid + g - solid_start[my_rank]);
    return {rows.begin(), rows.end()};
  }

  void FsiInterface::to_fluid(const dealii::PETScWrappers::MPI::Vector &d, dealii::PETScWrappers::MPI::Vector &x) const
  {
    check_petsc(MatMult(twin, d, x), "MatMult");
  }

  std::vector<double> FsiInterface::at_condensed(const dealii::PETScWrappers::MPI::Vector &x) const
  {
    std::vector<double> out;
    out.reserve(condensed_fluid.size());
    for (const PetscInt g : condensed_fluid)
      out.push_back(x(g));
    return out;
  }

  void FsiInterface::split(const dealii::PETScWrappers::MPI::Vector &system, dealii::PETScWrappers::MPI::Vector &fluid_part,
                           dealii::PETScWrappers::MPI::Vector &solid_part) const
  {
    const PetscScalar *all;
    PetscScalar       *f, *s;
    check_petsc(VecGetArrayRead(system, &all), "VecGetArrayRead");
    check_petsc(VecGetArray(fluid_part, &f), "VecGetArray");
    check_petsc(VecGetArray(solid_part, &s), "VecGetArray");
    std::copy(all, all + n_fluid, f);
    std::copy(all + n_fluid, all + n_fluid + n_solid, s);
    check_petsc(VecRestoreArray(solid_part, &s), "VecRestoreArray");
    check_petsc(VecRestoreArray(fluid_part, &f), "VecRestoreArray");
    check_petsc(VecRestoreArrayRead(system, &all), "VecRestoreArrayRead");
  }
} // namespace heart::mechanics
