#include "cell_matrix.h"

#include "errors.h"

#include <algorithm>
#include <cmath>

namespace heart
{
  void check_petsc(PetscErrorCode code, const char *what)
  {
    if (code != 0)
      throw RunError(std::string("PETSc: ") + what + " failed with error " + std::to_string(code));
  }

  CellMatrix::CellMatrix(MPI_Comm comm, const dealii::IndexSet &owned,
                         const std::vector<dealii::types::global_dof_index> &cell_dofs, unsigned int dofs_per_cell,
                         unsigned int block_size)
    : CellMatrix(comm, owned, std::vector<Segment>{{&cell_dofs, dofs_per_cell}}, block_size)
  {}

  CellMatrix::CellMatrix(MPI_Comm comm, const dealii::IndexSet &owned, const std::vector<Segment> &segments,
                         unsigned int block_size)
  {
    const PetscInt n_local = owned.n_elements(), n = owned.size();
    check_petsc(MatCreate(comm, &matrix), "MatCreate");
    check_petsc(MatSetSizes(matrix, n_local, n_local, n, n), "MatSetSizes");
    check_petsc(MatSetType(matrix, MATAIJ), "MatSetType");
    check_petsc(MatSetBlockSize(matrix, PetscInt(block_size)), "MatSetBlockSize");
    set_positions(segments);
  }

  CellMatrix::CellMatrix(Mat existing, const std::vector<dealii::types::global_dof_index> &cell_dofs,
                         unsigned int dofs_per_cell)
    : matrix(existing)
    , owned_matrix(false)
  {
    set_positions({{&cell_dofs, dofs_per_cell}});
  }

  void CellMatrix::set_positions(const std::vector<Segment> &segments)
  {
    std::vector<PetscInt> rows, columns;
    for (const Segment &s : segments)
    {
      segment_start.push_back(rows.size());
      entries_per_cell.push_back(s.dofs_per_cell * s.dofs_per_cell);
      const std::size_t cells = s.cell_dofs->size() / s.dofs_per_cell;
      rows.reserve(rows.size() + cells * entries_per_cell.back());
      columns.reserve(rows.capacity());
      for (std::size_t k = 0; k < cells; ++k)
        for (unsigned int i = 0; i < s.dofs_per_cell; ++i)
          for (unsigned int j = 0; j < s.dofs_per_cell; ++j)
          {
            rows.push_back(PetscInt((*s.cell_dofs)[k * s.dofs_per_cell + i]));
            columns.push_back(PetscInt((*s.cell_dofs)[k * s.dofs_per_cell + j]));
          }
    }
    block_values.assign(rows.size(), 0.0);
    check_petsc(MatSetPreallocationCOO(matrix, PetscCount(rows.size()), rows.data(), columns.data()),
                "MatSetPreallocationCOO");
  }

  CellMatrix::~CellMatrix()
  {
    if (matrix && owned_matrix)
      MatDestroy(&matrix);
  }

  void CellMatrix::set_cell(unsigned int segment, unsigned int k, const double *local)
  {
    const unsigned int n = entries_per_cell[segment];
    std::copy(local, local + n, block_values.begin() + segment_start[segment] + std::size_t(k) * n);
  }

  void BlockPlacement::add_cell(unsigned int k, unsigned int n, const dealii::types::global_dof_index *own,
                                const double *R, double *K, dealii::PETScWrappers::MPI::Vector &residual,
                                CellMatrix *jacobian) const
  {
    const dealii::types::global_dof_index *rows = dofs.empty() ? own : dofs.data() + std::size_t(k) * n;
    residual.add(n, rows, R);
    if (!jacobian)
      return;
    if (!column_factor.empty())
      for (unsigned int j = 0; j < n; ++j)
        if (const double f = column_factor[std::size_t(k) * n + j]; f != 1)
          for (unsigned int i = 0; i < n; ++i)
            K[i * n + j] *= f;
    jacobian->set_cell(segment, k, K);
  }

  void CellMatrix::sum_cells()
  {
    check_petsc(MatSetValuesCOO(matrix, block_values.data(), INSERT_VALUES), "MatSetValuesCOO");
  }

  void CellMatrix::finish(const std::vector<PetscInt> &fixed, dealii::PETScWrappers::MPI::Vector &rhs)
  {
    sum_cells();
    Vec diagonal;
    check_petsc(MatCreateVecs(matrix, &diagonal, nullptr), "MatCreateVecs");
    check_petsc(MatGetDiagonal(matrix, diagonal), "MatGetDiagonal");
    PetscReal sum;
    PetscInt  n;
    check_petsc(VecNorm(diagonal, NORM_1, &sum), "VecNorm");
    check_petsc(VecGetSize(diagonal, &n), "VecGetSize");
    check_petsc(VecDestroy(&diagonal), "VecDestroy");
    check_petsc(MatZeroRowsColumns(matrix, PetscInt(fixed.size()), fixed.data(), sum / n, nullptr, nullptr),
                "MatZeroRowsColumns");
    for (const PetscInt row : fixed)
      rhs(row) = 0;
    rhs.compress(dealii::VectorOperation::insert);
  }

  double finish_assembly(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                         const std::vector<PetscInt> &constrained, bool constrain, const std::string &block,
                         const std::string &rejected, const std::string &when)
  {
    residual.compress(dealii::VectorOperation::add);
    const MPI_Comm comm        = residual.get_mpi_communicator();
    const bool     any_rejected = dealii::Utilities::MPI::max(int(!rejected.empty()), comm);
    // The matrix is finished even then: it stays assembled for a retry with a smaller step.
    if (jacobian)
      jacobian->finish(constrained, residual);
    else if (constrain)
    {
      for (const PetscInt row : constrained)
        residual(row) = 0;
      residual.compress(dealii::VectorOperation::insert);
    }
    if (any_rejected)
      throw RunError(block + ": " + (rejected.empty() ? std::string("inverted element on another rank") : rejected) +
                     " " + when);
    const double norm = residual.l2_norm();
    if (!std::isfinite(norm))
      throw RunError(block + ": the residual is not finite " + when);
    return norm;
  }
} // namespace heart
