// Newton's stopping test on ale_solver's nonlinear lifting (MeshLifting, NewtonSolver), on a
// box whose top face is sheared: a tolerance below what the residual can be computed to ends at
// the residual's round-off floor (NonlinearBlock::residual_round_off), and without the floor the
// iterates stay at it, within a factor of ten either way, so the estimate is the real floor.
// Above the floor the GMRES + GAMG solves (right-preconditioned) reduce the true residual by
// their tolerance. On one rank and on two.

#include "block_linear_solver.h"
#include "cell_matrix.h"
#include "mesh_lifting.h"
#include "newton_solver.h"
#include "simplex_space.h"
#include "tet_mesh.h"
#include "timers.h"
#include "errors.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace heart;
using namespace heart::ale;

namespace
{
  constexpr unsigned int moving_id = 20, fixed_id = 12, free_id = 30;

  constexpr const char *shear = "0.2 * t * y; 0.1 * t * x; -0.1 * t * (x + y)";

  /// A 1 cm box: bottom held, top moved (by default sheared by up to 2 mm), the sides free.
  struct ShearedBox
  {
    explicit ShearedBox(const NewtonSettings &settings, const std::string &top_displacement = shear)
      : mesh(MPI_COMM_WORLD, kuhn_box(4, 0.01, [](unsigned int axis, bool at_max) {
          return axis != 2 ? free_id : at_max ? moving_id : fixed_id;
        }))
      , space(mesh, 1, 3)
      , lifting(space, parameters(top_displacement), timers)
      , matrix(MPI_COMM_WORLD, space.owned(), lifting.cell_dofs(), 12, 3)
      , linear(MPI_COMM_WORLD, matrix, lifting.owned_nodes(), BlockLinearSolver::Method::amg, "ale")
      , newton(lifting, matrix, linear, space.owned_vector(), settings, timers)
    {
      lifting.begin_step(1.0);
    }

    static AleParameters parameters(const std::string &top_displacement)
    {
      AleParameters p;
      p.moving                = {moving_id};
      p.fixed                 = {fixed_id};
      p.boundary_displacement = top_displacement;
      return p;
    }

    NewtonRecord solve()
    {
      double reference = 0;
      return newton.solve(reference, [](unsigned int) { return true; });
    }

    Timers             timers;
    DistributedMesh    mesh;
    SimplexSpace       space;
    MeshLifting        lifting;
    CellMatrix         matrix;
    BlockLinearSolver  linear;
    NewtonSolver       newton;
  };

  NewtonSettings below_round_off(double round_off_factor, unsigned int max_iterations)
  {
    NewtonSettings s;
    s.tolerance           = 1e-30;
    s.increment_tolerance = 0;
    s.linear_tolerance    = 1e-3;
    s.round_off_factor    = round_off_factor;
    s.max_iterations      = max_iterations;
    return s;
  }
} // namespace

TEST(LiftingNewton, AToleranceBelowRoundOffEndsAtTheResidualsRoundOffFloor)
{
  ShearedBox         box(below_round_off(10, 20));
  const NewtonRecord record = box.solve();
  SCOPED_TRACE(record.history());
  ASSERT_TRUE(record.converged);
  EXPECT_TRUE(record.at_round_off);
  ASSERT_GT(record.round_off, 0);
  EXPECT_GT(record.residuals.front(), 1e6 * record.round_off);
  EXPECT_LE(record.residuals.back(), 10 * record.round_off);
  // Inexact Newton with the true residual reduced by the Krylov tolerance 1e-3 per solve: once
  // the quadratic term is small, each iteration gains at least a factor 1/(2e-3).
  for (std::size_t k = 1; k + 1 < record.residuals.size(); ++k)
  {
    const bool asymptotic =
      record.residuals[k] < 1e-3 * record.residuals.front() && record.residuals[k + 1] > 10 * record.round_off;
    EXPECT_TRUE(!asymptotic || record.residuals[k + 1] <= 2e-3 * record.residuals[k])
      << "iteration " << k << ": " << record.residuals[k] << " -> " << record.residuals[k + 1];
  }
}

TEST(LiftingNewton, WithoutTheFloorTheIteratesStayAtTheEstimatedRoundOff)
{
  ShearedBox         box(below_round_off(0, 10));
  const NewtonRecord record = box.solve();
  SCOPED_TRACE(record.history());
  EXPECT_FALSE(record.converged);
  const double last_three_min = *std::min_element(record.residuals.end() - 3, record.residuals.end());
  const double last_three_max = *std::max_element(record.residuals.end() - 3, record.residuals.end());
  EXPECT_GE(last_three_min, 0.1 * record.round_off);
  EXPECT_LE(last_three_max, 10 * record.round_off);
}

// Backtracking Newton assembles again after a rejected iterate: the rejection must leave the
// block's vectors assembled (the round-off sums were once left with additions pending, and
// the next assembly stopped the run with a PETSc error).
TEST(LiftingNewton, AnAssemblyAfterARejectedIterateWorks)
{
  ShearedBox                         box(below_round_off(10, 20), "0; 0; -0.02 * t"); // top below the bottom at t = 1
  dealii::PETScWrappers::MPI::Vector residual = box.space.owned_vector();
  EXPECT_THROW(box.lifting.assemble(residual, &box.matrix), RunError);
  box.lifting.begin_step(0.01);
  EXPECT_NO_THROW(box.lifting.assemble(residual, &box.matrix));
  const NewtonRecord record = box.solve();
  EXPECT_TRUE(record.converged) << record.history();
}
