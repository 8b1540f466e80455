// ReusedPreconditioner (common/reused_preconditioner.h) on a 1D Laplacian: a kept
// preconditioner is reused, every build is on a new KSP, a stale one is rebuilt without being
// asked, and a solve that cannot converge is an error. A LowRankOperator (common/
// low_rank_operator.h) solved with the preconditioner of its sparse part gives the
// Sherman–Morrison solution. On one rank and, through mpirun -np 2, on two; the solution is
// checked by its true residual.
#include "cell_matrix.h"
#include "errors.h"
#include "low_rank_operator.h"
#include "reused_preconditioner.h"

#include <deal.II/base/mpi.h>
#include <deal.II/lac/petsc_vector.h>

#include <gtest/gtest.h>

#include <petscksp.h>

#include <string>

namespace
{
  constexpr PetscInt rows_per_rank = 200;

  /// tridiag(-1, diagonal(i), -1) with n rows per rank; diagonal 2 and no shift at the ends is
  /// the singular Neumann Laplacian (constants in its kernel).
  class Tridiagonal
  {
  public:
    Tridiagonal()
    {
      heart::check_petsc(MatCreateAIJ(MPI_COMM_WORLD, rows_per_rank, rows_per_rank, PETSC_DETERMINE, PETSC_DETERMINE,
                                      3, nullptr, 1, nullptr, &matrix),
                         "MatCreateAIJ");
    }
    ~Tridiagonal() { MatDestroy(&matrix); }

    /// Sets the rows; `diagonal(i, n)` for the global row i of n.
    template <typename Diagonal>
    void fill(Diagonal diagonal)
    {
      PetscInt first, end, n;
      heart::check_petsc(MatGetOwnershipRange(matrix, &first, &end), "MatGetOwnershipRange");
      heart::check_petsc(MatGetSize(matrix, &n, nullptr), "MatGetSize");
      for (PetscInt i = first; i < end; ++i)
      {
        const PetscInt    columns[3] = {i - 1, i, i + 1};
        const PetscScalar values[3]  = {-1, diagonal(i, n), -1};
        const PetscInt    offset     = i == 0 ? 1 : 0;
        const PetscInt    count      = 3 - offset - (i == n - 1 ? 1 : 0);
        heart::check_petsc(MatSetValues(matrix, 1, &i, count, columns + offset, values + offset, INSERT_VALUES),
                           "MatSetValues");
      }
      heart::check_petsc(MatAssemblyBegin(matrix, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
      heart::check_petsc(MatAssemblyEnd(matrix, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
    }

    Mat matrix = nullptr;
  };

  dealii::IndexSet owned_rows(Mat matrix)
  {
    PetscInt first, end, n;
    heart::check_petsc(MatGetOwnershipRange(matrix, &first, &end), "MatGetOwnershipRange");
    heart::check_petsc(MatGetSize(matrix, &n, nullptr), "MatGetSize");
    dealii::IndexSet owned(n);
    owned.add_range(first, end);
    return owned;
  }

  /// ||b - A x|| / ||b||, computed apart from the solver.
  double relative_residual(Mat matrix, const dealii::PETScWrappers::MPI::Vector &b,
                           const dealii::PETScWrappers::MPI::Vector &x)
  {
    dealii::PETScWrappers::MPI::Vector r(b);
    heart::check_petsc(MatMult(matrix, x, r), "MatMult");
    r.sadd(-1.0, 1.0, b);
    return r.l2_norm() / b.l2_norm();
  }

  /// GMRES with block-Jacobi ILU(0) (exact on one rank for a tridiagonal matrix, a few
  /// iterations on two) or another preconditioner. Counts the KSPs it makes.
  struct Solver
  {
    explicit Solver(Mat matrix, PCType type = PCBJACOBI)
      : reuse("test: GMRES", [this, matrix, type]() {
        ++created;
        KSP ksp = heart::right_preconditioned_gmres(MPI_COMM_WORLD, "test_", matrix);
        PC  pc;
        heart::check_petsc(KSPGetPC(ksp, &pc), "KSPGetPC");
        heart::check_petsc(PCSetType(pc, type), "PCSetType");
        return ksp;
      })
    {}
    unsigned int                created = 0;
    heart::ReusedPreconditioner reuse;
  };

  struct Fixture : ::testing::Test
  {
    Fixture()
    {
      a.fill([](PetscInt, PetscInt) { return 2.05; });
      b.reinit(owned_rows(a.matrix), MPI_COMM_WORLD);
      x.reinit(b);
      b = 1.0;
    }
    Tridiagonal                        a;
    dealii::PETScWrappers::MPI::Vector b, x;
  };

  TEST_F(Fixture, KeepsThePreconditionerUntilAskedAndBuildsOnANewKsp)
  {
    Solver solver(a.matrix);
    solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
    EXPECT_LT(relative_residual(a.matrix, b, x), 1e-10);
    EXPECT_EQ(solver.reuse.setups(), 1u);

    x = 0;
    solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
    EXPECT_LT(relative_residual(a.matrix, b, x), 1e-10);
    EXPECT_EQ(solver.reuse.setups(), 1u);
    EXPECT_EQ(solver.created, 1u);

    x = 0;
    solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, true);
    EXPECT_LT(relative_residual(a.matrix, b, x), 1e-10);
    EXPECT_EQ(solver.reuse.setups(), 2u);
    EXPECT_EQ(solver.created, 2u);
  }

  TEST_F(Fixture, RebuildsAStalePreconditionerUnasked)
  {
    Solver solver(a.matrix);
    const unsigned int fresh = solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
    // Far from the matrix it was built on, the kept preconditioner needs many more iterations:
    // that solve still converges, and the next one is made on a new build.
    a.fill([](PetscInt i, PetscInt) { return 2.05 + 40.0 * (i % 7 == 0); });
    x                        = 0;
    const unsigned int stale = solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
    EXPECT_LT(relative_residual(a.matrix, b, x), 1e-10);
    EXPECT_GT(stale, 2 * fresh + 5);
    EXPECT_EQ(solver.reuse.setups(), 1u);

    x                          = 0;
    const unsigned int rebuilt = solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
    EXPECT_LT(relative_residual(a.matrix, b, x), 1e-10);
    EXPECT_EQ(solver.reuse.setups(), 2u);
    EXPECT_LT(rebuilt, stale);
  }

  TEST_F(Fixture, ASolveThatCannotConvergeIsAnErrorNamingTheSolver)
  {
    // The Neumann Laplacian with b = 1 + e_0: b is not in its range, so no x reaches 1e-10
    // (Jacobi: a factorisation would meet a zero pivot first).
    a.fill([](PetscInt i, PetscInt n) { return (i == 0 || i == n - 1) ? 1.0 : 2.0; });
    if (owned_rows(a.matrix).is_element(0))
      b(0) = 2.0;
    b.compress(dealii::VectorOperation::insert);
    Solver solver(a.matrix, PCJACOBI);
    try
    {
      solver.reuse.solve(a.matrix, a.matrix, b, x, 1e-10, false);
      FAIL() << "no error";
    }
    catch (const heart::RunError &e)
    {
      EXPECT_NE(std::string(e.what()).find("test: GMRES did not converge"), std::string::npos) << e.what();
    }
    // The first build failed, so the solve was repeated on a second one.
    EXPECT_EQ(solver.created, 2u);
  }

  TEST_F(Fixture, ALowRankTermIsSolvedWithThePreconditionerOfTheSparsePart)
  {
    // A = K + Z w wᵀ with w the sum of the first rows' unit vectors: the shape of a 0D
    // impedance on a section (docs/valves.md). Against Sherman–Morrison from two solves with K:
    // x = y - (wᵀy / (1/Z + wᵀs)) s, y = K⁻¹b, s = K⁻¹w.
    const double            Z = 3.0;
    heart::LowRankTerm      term;
    dealii::PETScWrappers::MPI::Vector w(b);
    w = 0;
    for (PetscInt i = 0; i < 10; ++i)
      if (owned_rows(a.matrix).is_element(i))
        w(i) = 1.0;
    w.compress(dealii::VectorOperation::insert);
    term.u = {w};
    term.u[0] *= Z;
    term.v = {w};
    term.active = true;
    heart::LowRankOperator op;
    op.add(term);
    Mat A = op.get(a.matrix);
    ASSERT_NE(A, a.matrix);

    Solver plain(a.matrix);
    dealii::PETScWrappers::MPI::Vector y(b), s(b);
    const unsigned int plain_iterations = plain.reuse.solve(a.matrix, a.matrix, b, y, 1e-12, false);
    plain.reuse.solve(a.matrix, a.matrix, w, s, 1e-12, false);
    dealii::PETScWrappers::MPI::Vector expected(y);
    expected.add(-(w * y) / (1.0 / Z + w * s), s);

    Solver             low_rank(a.matrix);
    const unsigned int iterations = low_rank.reuse.solve(A, a.matrix, b, x, 1e-10, false);
    EXPECT_LT(relative_residual(A, b, x), 1e-10);
    x -= expected;
    EXPECT_LT(x.l2_norm(), 1e-8 * expected.l2_norm());
    // ILU(0) is exact for K on one rank: the term costs about one iteration more.
    EXPECT_LE(iterations, plain_iterations + 2) << plain_iterations;

    // Inactive, the operator is the matrix itself; constrained rows leave the term.
    term.active = false;
    EXPECT_EQ(op.get(a.matrix), a.matrix);
    std::vector<PetscInt> rows;
    for (PetscInt i = 0; i < 10; ++i)
      if (owned_rows(a.matrix).is_element(i))
        rows.push_back(i);
    heart::constrain(term, rows);
    EXPECT_EQ(term.v[0].l2_norm(), 0.0);
  }
} // namespace
