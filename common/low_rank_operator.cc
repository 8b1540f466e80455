#include "low_rank_operator.h"

#include "cell_matrix.h"
#include "errors.h"

namespace heart
{
  void constrain(LowRankTerm &term, const std::vector<PetscInt> &rows)
  {
    for (auto *vectors : {&term.u, &term.v})
      for (auto &vector : *vectors)
      {
        for (const PetscInt row : rows)
          vector(row) = 0;
        vector.compress(dealii::VectorOperation::insert);
      }
  }

  LowRankOperator::~LowRankOperator()
  {
    if (shell)
      MatDestroy(&shell);
  }

  PetscErrorCode LowRankOperator::apply(Mat A, Vec x, Vec y)
  {
    void *context;
    PetscCall(MatShellGetContext(A, &context));
    const auto        &self = *static_cast<const LowRankOperator *>(context);
    const LowRankTerm &term = *self.low_rank;
    const std::size_t  rank = term.u.size();
    std::vector<Vec>   u(rank), v(rank);
    for (std::size_t c = 0; c < rank; ++c)
      u[c] = term.u[c], v[c] = term.v[c];
    std::vector<PetscScalar> dots(rank);
    PetscCall(MatMult(self.matrix, x, y));
    PetscCall(VecMDot(x, PetscInt(rank), v.data(), dots.data())); // one reduction for all of them
    PetscCall(VecMAXPY(y, PetscInt(rank), dots.data(), u.data()));
    return 0;
  }

  Mat LowRankOperator::get(Mat K)
  {
    matrix = K;
    if (!low_rank || !low_rank->active)
      return K;
    if (!shell)
    {
      PetscInt m, n, M, N;
      check_petsc(MatGetLocalSize(K, &m, &n), "MatGetLocalSize");
      check_petsc(MatGetSize(K, &M, &N), "MatGetSize");
      MPI_Comm comm;
      check_petsc(PetscObjectGetComm(reinterpret_cast<PetscObject>(K), &comm), "PetscObjectGetComm");
      check_petsc(MatCreateShell(comm, m, n, M, N, this, &shell), "MatCreateShell");
      check_petsc(MatShellSetOperation(shell, MATOP_MULT, reinterpret_cast<void (*)(void)>(apply)),
                  "MatShellSetOperation");
    }
    return shell;
  }
} // namespace heart
