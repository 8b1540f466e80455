#include "fsi_linear_solver.h"

#include "errors.h"


namespace heart::mechanics
{
  FsiLinearSolver::Coupling FsiLinearSolver::parse(const std::string &name)
  {
    if (name == "lower triangular")
      return Coupling::lower_triangular;
    if (name == "solid first")
      return Coupling::solid_first;
    if (name == "symmetric")
      return Coupling::symmetric;
    if (name == "diagonal")
      return Coupling::diagonal;
    throw RunError("FsiLinearSolver: unknown coupling '" + name + "'");
  }

  FsiLinearSolver::FsiLinearSolver(MPI_Comm comm, const CellMatrix &matrix, const FsiInterface &sigma,
                                   const std::vector<dealii::Point<3>> &solid_nodes, Coupling coupling,
                                   FluidLinearSolver::VelocityPreconditioner velocity)
    : matrix(matrix)
    , coupling(coupling)
    , velocity(velocity)
    , reuse("fsi: GMRES + block preconditioner", [this, comm]() { return create_krylov_solver(comm); })
  {
    for (const auto &x : solid_nodes)
      coordinates.insert(coordinates.end(), {x[0], x[1], x[2]});
    check_petsc(ISCreateStride(comm, sigma.n_fluid_rows(), sigma.first_row(), 1, &fluid_rows), "ISCreateStride");
    check_petsc(ISCreateStride(comm, sigma.n_solid_rows(), sigma.first_row() + sigma.n_fluid_rows(), 1, &solid_rows),
                "ISCreateStride");
    check_petsc(ISSetBlockSize(fluid_rows, 4), "ISSetBlockSize");
    check_petsc(ISSetBlockSize(solid_rows, 3), "ISSetBlockSize");
  }

  KSP FsiLinearSolver::create_krylov_solver(MPI_Comm comm)
  {
    KSP ksp = right_preconditioned_gmres(comm, "fsi_", matrix.petsc());
    // Deflated GMRES (Erhel, Burrage & Pohl 1996) with PETSc's defaults (restart 30, one
    // deflated eigenvalue per restart). In the left heart's isovolumetric contraction the block
    // sweep leaves a few slow modes (the enclosed LV's pressure against its wall): GMRES
    // needs 100-480 iterations per solve there and DGMRES about 52, as early in the beat
    // (docs/fsi.md).
    check_petsc(KSPSetType(ksp, KSPDGMRES), "KSPSetType");
    PC pc;
    check_petsc(KSPGetPC(ksp, &pc), "KSPGetPC");
    check_petsc(PCSetType(pc, PCFIELDSPLIT), "PCSetType");
    // A multiplicative split applies its blocks in the order they were named.
    const bool fluid_first = coupling != Coupling::solid_first;
    for (const bool fluid : {fluid_first, !fluid_first})
      check_petsc(PCFieldSplitSetIS(pc, fluid ? "fluid" : "solid", fluid ? fluid_rows : solid_rows), "PCFieldSplitSetIS");
    check_petsc(PCFieldSplitSetType(pc, coupling == Coupling::diagonal    ? PC_COMPOSITE_ADDITIVE
                                        : coupling == Coupling::symmetric ? PC_COMPOSITE_SYMMETRIC_MULTIPLICATIVE
                                                                          : PC_COMPOSITE_MULTIPLICATIVE),
                "PCFieldSplitSetType");
    PetscInt n_splits;
    KSP     *sub;
    check_petsc(PCFieldSplitGetSubKSP(pc, &n_splits, &sub), "PCFieldSplitGetSubKSP");
    for (PetscInt s = 0; s < n_splits; ++s)
    {
      const bool fluid = (s == 0) == fluid_first;
      check_petsc(KSPSetType(sub[s], KSPPREONLY), "KSPSetType");
      PC          sub_pc;
      const char *prefix;
      check_petsc(KSPGetPC(sub[s], &sub_pc), "KSPGetPC");
      check_petsc(KSPGetOptionsPrefix(sub[s], &prefix), "KSPGetOptionsPrefix");
      if (fluid)
        set_up_fluid_preconditioner(sub_pc, prefix, velocity);
      else
      {
        check_petsc(PCSetType(sub_pc, PCGAMG), "PCSetType");
        solid_pc = sub_pc;
      }
    }
    check_petsc(PetscFree(sub), "PetscFree");
    check_petsc(KSPSetFromOptions(ksp), "KSPSetFromOptions");
    // GAMG builds the rigid-body modes from the coordinates once its block has a matrix
    // (with 3 DoFs per node): after the split's set-up.
    check_petsc(KSPSetUp(ksp), "KSPSetUp");
    check_petsc(PCSetCoordinates(solid_pc, 3, PetscInt(coordinates.size() / 3), coordinates.data()), "PCSetCoordinates");
    return ksp;
  }

  FsiLinearSolver::~FsiLinearSolver()
  {
    if (fluid_rows)
      ISDestroy(&fluid_rows);
    if (solid_rows)
      ISDestroy(&solid_rows);
  }

  unsigned int FsiLinearSolver::solve(const dealii::PETScWrappers::MPI::Vector &b, dealii::PETScWrappers::MPI::Vector &x,
                                      double tolerance, bool rebuild)
  {
    return reuse.solve(op.get(matrix.petsc()), matrix.petsc(), b, x, tolerance, rebuild);
  }
} // namespace heart::mechanics
