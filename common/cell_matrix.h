#pragma once

#include <deal.II/base/index_set.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/petsc_vector.h>

#include <petscmat.h>

#include <string>
#include <vector>

namespace heart
{
  /// Throws a RunError naming the PETSc call when `code` is an error.
  void check_petsc(PetscErrorCode code, const char *what);

  /// A distributed PETSc AIJ matrix that is the sum of dense cell blocks, with the block size of
  /// the field (3 displacement components, or 3 velocity components and the pressure per
  /// node): the nodes' components are consecutive DoFs. The positions of every cell block's
  /// entries (and which rank owns their rows) are found once, so that an assembly copies
  /// values instead of searching rows (MatSetPreallocationCOO). deal.II 9.4's PETSc wrappers
  /// can neither set a block size nor fill by COO, hence the direct PETSc calls.
  class CellMatrix
  {
  public:
    /// `cell_dofs` are the global DoFs of every locally owned cell, `dofs_per_cell` after each
    /// other.
    CellMatrix(MPI_Comm comm, const dealii::IndexSet &owned,
               const std::vector<dealii::types::global_dof_index> &cell_dofs, unsigned int dofs_per_cell,
               unsigned int block_size);
    /// Cells of several blocks in one system (the monolithic FSI): one segment per block, its
    /// cells' DoFs in the system's numbering.
    struct Segment
    {
      const std::vector<dealii::types::global_dof_index> *cell_dofs;
      unsigned int                                        dofs_per_cell;
    };
    CellMatrix(MPI_Comm comm, const dealii::IndexSet &owned, const std::vector<Segment> &segments,
               unsigned int block_size);
    /// Fills a matrix made elsewhere (a deal.II one, so that its solvers and preconditioners
    /// apply) with the blocks of these cells; the matrix is not owned. Its pattern becomes the
    /// cells' (MatSetPreallocationCOO replaces the one it was made with).
    CellMatrix(Mat existing, const std::vector<dealii::types::global_dof_index> &cell_dofs,
               unsigned int dofs_per_cell);
    ~CellMatrix();
    CellMatrix(const CellMatrix &) = delete;
    CellMatrix &operator=(const CellMatrix &) = delete;

    /// The dense block of cell k (in the order of `cell_dofs`, row-major); every cell's is set
    /// in an assembly.
    void set_cell(unsigned int k, const double *local) { set_cell(0, k, local); }
    /// Cell k of a segment.
    void set_cell(unsigned int segment, unsigned int k, const double *local);
    /// Sums the blocks (also into rows another rank owns) and makes the rows and columns of the
    /// `fixed` (owned) DoFs the identity, scaled by the mean diagonal so that they do not
    /// distort the spectrum the preconditioners see; their right-hand side entries become zero
    /// (homogeneous increments).
    void finish(const std::vector<PetscInt> &fixed, dealii::PETScWrappers::MPI::Vector &rhs);
    /// Sums the blocks (also into rows another rank owns); the matrix is then assembled.
    void sum_cells();

    Mat petsc() const { return matrix; }

  private:
    /// Where every block entry goes (the COO positions), given to the matrix once.
    void set_positions(const std::vector<Segment> &segments);

    Mat                 matrix = nullptr;
    bool                owned_matrix = true;
    std::vector<double>       block_values; ///< the cells' blocks, in the order given to the constructor
    std::vector<std::size_t>  segment_start;    ///< of each segment in block_values
    std::vector<unsigned int> entries_per_cell; ///< of each segment
  };

  /// Where a block's cells go in the system it is handed: by default its own (its DoFs, the
  /// matrix's only segment); in a monolithic system, its rows and columns renumbered and the
  /// columns of DoFs that are condensed onto another block's unknowns scaled (the fluid's
  /// interface velocities, u_Σ = (d - d^n) / Δt: factor 1 / Δt).
  struct BlockPlacement
  {
    std::vector<dealii::types::global_dof_index> dofs;          ///< per cell DoF; empty: the block's own
    std::vector<double>                          column_factor; ///< per cell DoF; empty: 1
    unsigned int                                 segment = 0;

    /// Adds cell k's residual R (n entries) and, with a matrix, its block K (n x n, row-major;
    /// its columns are scaled in place) to the system. `own` are the cell's DoFs in the
    /// block's numbering.
    void add_cell(unsigned int k, unsigned int n, const dealii::types::global_dof_index *own, const double *R, double *K,
                  dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian) const;
  };

  /// Ends a block's assembly (collective): sums the residual over the ranks; with a matrix,
  /// CellMatrix::finish, else, when `constrain`, zero residual rows for the `constrained` DoFs.
  /// Then a cell the block rejected on any rank stops the run: `rejected` is this rank's reason
  /// (empty if none), and the error reads "<block>: <reason> <when>". A non-finite residual
  /// stops it too. Returns |R|.
  double finish_assembly(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                         const std::vector<PetscInt> &constrained, bool constrain, const std::string &block,
                         const std::string &rejected, const std::string &when);
} // namespace heart
