#include "fluid_linear_solver.h"

#include "errors.h"

#include <set>
#include <string>

namespace heart::mechanics
{
  namespace
  {
    /// An option of the fluid's solver, unless the user's PETSC_OPTIONS set it. The options
    /// database is global: the defaults this solver put there are told from the user's, so
    /// that a second solver (another velocity preconditioner) sets its own.
    void default_option(const std::string &name, const std::string &value)
    {
      static std::set<std::string> ours;
      PetscBool                    set = PETSC_FALSE;
      check_petsc(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set), "PetscOptionsHasName");
      if (set && !ours.count(name))
        return;
      check_petsc(PetscOptionsSetValue(nullptr, name.c_str(), value.c_str()), "PetscOptionsSetValue");
      ours.insert(name);
    }
  } // namespace

  void set_up_fluid_preconditioner(PC pc, const std::string &prefix, FluidLinearSolver::VelocityPreconditioner velocity)
  {
    check_petsc(PCSetType(pc, PCFIELDSPLIT), "PCSetType");
    check_petsc(PCFieldSplitSetBlockSize(pc, 4), "PCFieldSplitSetBlockSize");
    const PetscInt velocity_fields[3] = {0, 1, 2}, pressure_field[1] = {3};
    check_petsc(PCFieldSplitSetFields(pc, "u", 3, velocity_fields, velocity_fields), "PCFieldSplitSetFields");
    check_petsc(PCFieldSplitSetFields(pc, "p", 1, pressure_field, pressure_field), "PCFieldSplitSetFields");
    check_petsc(PCFieldSplitSetType(pc, PC_COMPOSITE_SCHUR), "PCFieldSplitSetType");
    check_petsc(PCFieldSplitSetSchurFactType(pc, PC_FIELDSPLIT_SCHUR_FACT_LOWER), "PCFieldSplitSetSchurFactType");
    check_petsc(PCFieldSplitSetSchurPre(pc, PC_FIELDSPLIT_SCHUR_PRE_SELFP, nullptr), "PCFieldSplitSetSchurPre");
    for (const std::string block : {"u", "p"})
      default_option("-" + prefix + "fieldsplit_" + block + "_ksp_type", "preonly");
    // Measured on the DFG channel (docs/fluid.md): BoomerAMG's defaults cost 4.7 ms per
    // pressure V-cycle on 7 k DoFs; HMIS, ext+i and aggressive coarsening cut the linear solve
    // by 5x (with ILU on F) at the same GMRES iterations.
    const std::string amg_options[][2] = {{"pc_type", "hypre"},
                                          {"pc_hypre_type", "boomeramg"},
                                          {"pc_hypre_boomeramg_coarsen_type", "HMIS"},
                                          {"pc_hypre_boomeramg_interp_type", "ext+i"},
                                          {"pc_hypre_boomeramg_agg_nl", "1"}};
    for (const auto &[key, value] : amg_options)
    {
      default_option("-" + prefix + "fieldsplit_p_" + key, value);
      if (velocity == FluidLinearSolver::VelocityPreconditioner::amg)
        default_option("-" + prefix + "fieldsplit_u_" + key, value);
    }
    if (velocity == FluidLinearSolver::VelocityPreconditioner::ilu)
      default_option("-" + prefix + "fieldsplit_u_pc_type", "bjacobi");
  }

  FluidLinearSolver::FluidLinearSolver(MPI_Comm comm, const CellMatrix &matrix, VelocityPreconditioner velocity)
    : matrix(matrix)
    , reuse("fluid: GMRES + block preconditioner", [comm, &matrix, velocity]() {
      KSP ksp = right_preconditioned_gmres(comm, "fluid_", matrix.petsc());
      PC  pc;
      check_petsc(KSPGetPC(ksp, &pc), "KSPGetPC");
      set_up_fluid_preconditioner(pc, "fluid_", velocity);
      check_petsc(KSPSetFromOptions(ksp), "KSPSetFromOptions");
      return ksp;
    })
  {}

  unsigned int FluidLinearSolver::solve(const dealii::PETScWrappers::MPI::Vector &b,
                                        dealii::PETScWrappers::MPI::Vector &x, double tolerance, bool rebuild)
  {
    return reuse.solve(op.get(matrix.petsc()), matrix.petsc(), b, x, tolerance, rebuild);
  }
} // namespace heart::mechanics
