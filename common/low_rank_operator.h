#pragma once

#include <deal.II/lac/petsc_vector.h>

#include <petscmat.h>
#include <petscsys.h>

#include <vector>

namespace heart
{
  /// A part of a system matrix that a sparse matrix cannot hold: A = K + Σ_c u_c v_cᵀ, a dense
  /// coupling of a few DoF sets through a few global quantities (the energy-consistent base's
  /// direction, a 0D model's impedance on a section). Inactive: A = K.
  struct LowRankTerm
  {
    std::vector<dealii::PETScWrappers::MPI::Vector> u, v;
    bool                                            active = false;
  };

  /// Entries `rows` of every u_c and v_c set to 0 (collective): the constrained rows of a
  /// system stay the identity, and their increments do not enter the term.
  void constrain(LowRankTerm &term, const std::vector<PetscInt> &rows);

  /// The operator K + Σ u_c v_cᵀ of a matrix and a LowRankTerm as Krylov solvers apply it:
  /// the matrix itself while the term is inactive, else a PETSc shell matrix that adds the term
  /// to K x. Preconditioners are built from K alone. With an exact one (an LU) the preconditioned
  /// operator is the identity plus a rank-r matrix, and the term costs GMRES about r more
  /// iterations; with AMG or a block preconditioner it adds a rank-r part to P⁻¹K.
  class LowRankOperator
  {
  public:
    LowRankOperator() = default;
    ~LowRankOperator();
    LowRankOperator(const LowRankOperator &) = delete;
    LowRankOperator &operator=(const LowRankOperator &) = delete;

    /// From now on the operator holds `term` (when active); the term is read at every product.
    void add(const LowRankTerm &term) { low_rank = &term; }
    /// The operator now: K, or the shell of K plus the active term. K is the same matrix
    /// object at every call (its values may change).
    Mat get(Mat K);

  private:
    static PetscErrorCode apply(Mat shell, Vec x, Vec y);

    Mat                matrix   = nullptr;
    const LowRankTerm *low_rank = nullptr;
    Mat                shell    = nullptr;
  };
} // namespace heart
