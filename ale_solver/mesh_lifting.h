#pragma once

#include "ale_parameters.h"
#include "cell_matrix.h"
#include "lifting_laws.h"
#include "newton_solver.h"
#include "simplex_space.h"
#include "timers.h"

#include <deal.II/base/function_parser.h>
#include <deal.II/lac/petsc_vector.h>

#include <string>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;
}

namespace heart::ale
{
  /// The quality of the lifted mesh over all ranks (q as in quality(); inf for inverted cells).
  struct MeshQuality
  {
    double       min_det_F = 0, best_quality = 0, worst_quality = 0;
    unsigned int inverted  = 0;
    double       volume    = 0; ///< of the lifted domain [m^3]
    double       cavity_volume = 0; ///< of the lifted ALE/Cavity subdomain (the domain if 0) [m^3]
    std::string  worst_place;   ///< where the worst (or first inverted) cell lies, reference position
  };

  /// The block of ale_solver: the displacement d_ALE of the fluid domain (P1, 3 components)
  /// that lifts the wall displacement into the domain, by the reference paper's nonlinear
  /// lifting or a linear one (harmonic, linear elastic). It holds d_ALE, the Dirichlet data of the moving and fixed
  /// boundaries, and assembles its residual and Jacobian into a system it is handed.
  class MeshLifting : public NonlinearBlock
  {
  public:
    MeshLifting(const SimplexSpace &space, const AleParameters &parameters, Timers &timers);

    /// Starts the step to t: the wall displacement of t on the moving boundaries, 0 on the
    /// fixed ones; elsewhere the first guess is extrapolated from the last two steps (or the
    /// last step's d_ALE). The incremental formulation re-poses the problem on the last step's mesh.
    void begin_step(double t);
    double assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian) override;
    void   update(const dealii::PETScWrappers::MPI::Vector &increment) override;
    double solution_norm() const override { return d.l2_norm(); }
    double residual_round_off() const override { return round_off; }
    /// The last solve's d_ALE is accepted (the incremental formulation's next base).
    void accept_step();
    /// Puts the last accepted d_ALE back (after a failed step, so that it can be written).
    void restore_accepted();
    /// The accepted d_ALE^n and d_ALE^(n-1) into a checkpoint, by partition-independent DoF
    /// ids, and back.
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in);

    /// The vertices of the moving boundaries whose DoFs this rank owns (mesh vertex ids, sorted)
    /// and their reference positions: the points of a received wall displacement.
    const std::vector<unsigned int>     &wall_ids() const { return wall.ids; }
    const std::vector<dealii::Point<3>> &wall_points() const { return wall.points; }
    /// From now on the moving boundaries take this displacement (3 per wall vertex, in the order
    /// of wall_ids()) instead of the Boundary displacement function.
    void set_wall_displacement(const std::vector<double> &d);
    /// The vertices of the locally owned cells (mesh ids, sorted), their positions and whether
    /// this rank owns their DoFs; d_ALE at them (3 per vertex).
    const std::vector<unsigned int>     &local_ids() const { return local.ids; }
    const std::vector<dealii::Point<3>> &local_points() const { return local.points; }
    const std::vector<char>             &local_owned() const { return local.owned; }
    std::vector<double>                  displacement_at_local_vertices() const;
    double              shortest_edge() const;

    MeshQuality quality() const;
    std::string write(const std::string &dir, const std::string &name, unsigned int index, double t) const;

    const std::vector<dealii::types::global_dof_index> &cell_dofs() const { return dofs; }
    const std::vector<dealii::Point<3>>                &owned_nodes() const { return nodes; }
    bool                                                linear() const { return p.choice.linear(); }
    /// A total linear lifting: its matrix is the same at every step.
    bool constant_operator() const { return p.choice.linear() && !p.choice.incremental; }

  private:
    void find_constraints();
    /// The step's wall displacement on the moving boundaries, 0 on the fixed ones.
    void set_boundary_values();
    void zero_fixed_rows(dealii::PETScWrappers::MPI::Vector &v) const;
    /// Of the current d_ALE over this rank's cells.
    double min_det_F() const;
    /// F = I + ∇d_ALE of cell k (current d_ALE, reference cell).
    Tensor<2, 3> deformation_gradient(unsigned int k) const;
    /// The wall and local vertex lists, once.
    void list_vertices();
    /// The cell's residual and Jacobian by the chosen lifting; false for an inverted cell.
    bool evaluate(const LiftingCell &cell, const double *cell_d, CellSystem &s) const;
    /// The cells on which the problem is posed: the reference mesh, or (incremental) the last step's.
    void build_cells();

    const SimplexSpace                          &space;
    AleParameters                                p;
    Timers                                      &timers;
    HarmonicLifting                              harmonic{VolumeStiffening()};
    LinearElasticLifting                         elastic{VolumeStiffening(), 0};
    bool                                         operator_assembled = false;
    std::vector<char>                            in_cavity; ///< per cell
    std::vector<dealii::types::global_dof_index> dofs;      ///< 12 per cell
    std::vector<unsigned int>                    positions; ///< the same, within the relevant set
    std::vector<std::array<Tensor<1, 3>, 4>>     reference; ///< each cell's reference vertices
    std::vector<LiftingCell>                     cells;     ///< as posed (reference or last step)
    std::vector<LiftingCell>                     reference_cells;
    std::vector<dealii::Point<3>>                nodes;     ///< of the owned DoF triples
    struct Constraint
    {
      PetscInt         dof;
      unsigned int     component;
      dealii::Point<3> x;
      bool             moving;
      unsigned int     vertex; ///< mesh vertex id
      unsigned int     wall = 0; ///< moving: its position in the wall list
    };
    /// Mesh vertex ids and positions; of the local list also the ownership and where one of the
    /// vertex's cells lists its DoFs (an index into `positions`).
    struct VertexList
    {
      std::vector<unsigned int>     ids;
      std::vector<dealii::Point<3>> points;
      std::vector<char>             owned;
      std::vector<unsigned int>     positions;
    };
    VertexList wall, local;
    /// A received wall displacement, 3 per wall vertex (empty: the function).
    std::vector<double>                          received_wall;
    std::vector<Constraint>                      constraints;
    std::vector<PetscInt>                        fixed_rows;
    dealii::FunctionParser<3>                    wall_function;
    double                                       time = 0;
    dealii::PETScWrappers::MPI::Vector           d, ghosted, accepted, ghosted_accepted;
    dealii::PETScWrappers::MPI::Vector           previous; ///< d_ALE^(n-1), for the extrapolated guess
    dealii::PETScWrappers::MPI::Vector           masked;   ///< a Newton increment, 0 on the boundary DoFs
    /// Per row the sum of |cell contributions| of the last residual, 0 on the boundary DoFs.
    dealii::PETScWrappers::MPI::Vector           magnitude;
    double                                       round_off = 0;
    bool                                         has_previous = false;
    std::vector<double>                          gathered, gathered_base;
  };
} // namespace heart::ale
