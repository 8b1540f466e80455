#pragma once

#include "activation_map.h"
#include "cell_matrix.h"
#include "conductivity_tensor.h"
#include "fibre_field.h"
#include "ionic_model.h"
#include "simplex_space.h"
#include "tet_mesh.h"
#include "timers.h"

#include <deal.II/base/index_set.h>
#include <deal.II/base/point.h>
#include <deal.II/distributed/fully_distributed_tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_simplex_p.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_fe.h>
#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>

#include <list>
#include <memory>
#include <string>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;
}

namespace heart::ep
{
  using dealii::Point;

  struct MonodomainParameters
  {
    unsigned int   degree = 1;    ///< P1 or P2 tetrahedra
    double         chi    = 1.4e5; ///< membrane surface-to-volume ratio [1/m]
    double         Cm     = 0.01;  ///< membrane capacitance [F/m^2]
    Conductivities sigma  = {0.1334177, 0.0176062, 0.0176062};
    Tensor<1, 3>   f0 = Tensor<1, 3>({1, 0, 0}), s0 = Tensor<1, 3>({0, 1, 0}),
                 n0 = Tensor<1, 3>({0, 0, 1}); ///< uniform fibre frame (slab geometries)
    bool           lumped_mass = false;
    std::string    ionic_model = "TTP06";
    CellType       cell_type   = CellType::epicardial;
    double         solver_tolerance = 1e-10; ///< CG, relative to the right-hand side
    /// CG's preconditioner: BoomerAMG, or Jacobi where chi C_m / dt M dominates the diffusion
    /// (coarse meshes at dt_EP = 0.1 ms: docs/ep.md).
    bool           jacobi = false;
    /// Deformation gradient of a prescribed, uniform deformation (identity: none). It
    /// enters as the geometric feedback of the reference paper's eq. (monodomain): J in the
    /// capacitive, ionic and applied terms and J F^-1 D_m(F) F^-T in the diffusion.
    Tensor<2, 3> F = dealii::unit_symmetric_tensor<3>();
  };

  /// Volumetric applied current [A/m^3], on during [start, start + duration) and again every
  /// `period` (0: once). Its shape is a box (Niederer 2011) or the reference paper's sum of
  /// Gaussians, A exp(-(|x - x_i| / radius)^2) over the points x_i.
  struct Stimulus
  {
    enum class Shape
    {
      box,
      gaussian
    } shape = Shape::box;
    Point<3>              lower, upper;
    std::vector<Point<3>> points;
    double                radius    = 0;
    double                amplitude = 0, start = 0, duration = 0, period = 0;

    /// Shape at x, between 0 and the number of points.
    double shape_at(const Point<3> &x) const;
    bool   on(double t) const;
  };

  /// The monodomain equation with an ionic model at the finite-element nodes (ionic current
  /// interpolation), semi-implicit in time as the reference paper's eq.
  /// (monodomain-time-discrete):
  ///   (chi Cm / dt) M v^{n+1} + K v^{n+1} = M [(chi Cm / dt) v^n - chi Cm I_ion^n + I_app^n],
  /// with I_ion^n from the ionic step at v^n. The matrix is SPD and constant for a fixed
  /// geometry: assembled once, solved by CG with one BoomerAMG set-up. SI units (v in V);
  /// the ionic model works in mV and ms.
  class Monodomain
  {
  public:
    Monodomain(MPI_Comm comm, const MonodomainParameters &parameters, Timers &timers);

    /// A box [lower, upper] of tetrahedra with edge `dx` (each hexahedron split in five or
    /// six), partitioned by METIS.
    void create_slab(const Point<3> &lower, const Point<3> &upper, double dx);
    /// A case-folder mesh (docs/geometry.md), partitioned by METIS, with the fibre frame given
    /// per mesh vertex (f0, s0, n0) and interpolated to the quadrature points.
    void create_from_mesh(const TetMesh &mesh, const FibreField &fibres);
    /// Degrees of freedom, matrices, preconditioner and ionic states for steps of `dt` [s],
    /// each made of `substeps` monodomain/ionic substeps (N_EP of the reference paper).
    void setup(double dt, unsigned int substeps, const Stimulus &stimulus);
    /// Every node starts from this potential [mV] and these ionic states (a prepaced cell),
    /// instead of the published initial values. Call after setup().
    void set_uniform_state(double V, const std::vector<double> &state);

    /// The potential and the ionic states of the owned nodes into a checkpoint and back, by
    /// partition-independent node ids (node_ids()). Call restore() after setup().
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in);
    /// Ids of the owned nodes, in the order of potential(), that do not depend on the partition.
    const std::vector<std::uint64_t> &node_ids() const { return space->owned_node_ids(); }

    /// Geometric feedback from a displacement field d (P1, of a case mesh), 3 values per entry
    /// of local_vertices(): F = I + ∇d and J = det F per cell replace the uniform F; the
    /// matrices, the stimulus load and the preconditioner are rebuilt. An inverted cell (J <= 0)
    /// is an error naming its position.
    void set_displacement(const std::vector<double> &displacement);
    /// The case mesh (empty for slabs).
    const TetMesh &case_mesh() const { return mesh(); }
    /// The mesh vertices of this rank's cells, sorted: where a displacement field is given, so
    /// that no rank holds a field of the whole mesh in the time loop.
    const std::vector<unsigned int> &local_vertices() const { return own_vertices; }
    /// One substep (dt / N_EP) from t: the ionic model at v^n, then the linear solve.
    void substep(double t);
    unsigned int n_substeps() const { return substeps; }
    double       substep_length() const { return dt; }

    /// The local nodes (owned degrees of freedom): potential [mV] and support points.
    const std::vector<double>   &potential() const { return v_mV; }
    const std::vector<Point<3>> &nodes() const { return points; }
    dealii::types::global_dof_index n_dofs() const { return space->n_dofs(); }
    unsigned int                 n_cells() const;
    unsigned int                 last_iterations() const { return iterations; }
    /// CG iterations per substep, averaged over the substeps of this run.
    double                       mean_iterations() const { return solves ? double(all_iterations) / solves : 0.0; }
    /// Stimulated nodes over all ranks (a stimulus that selects none is an error).
    unsigned long                n_stimulated() const;

    /// A nodal field (one value per local node) interpolated with the finite-element basis at
    /// points anywhere in the mesh; every rank gets all values (infinite where a node of the
    /// containing cell is). A point outside: an error.
    std::vector<double> evaluate(const std::vector<double> &field, const std::vector<Point<3>> &at) const;

    /// Intracellular calcium at the local nodes [mM].
    std::vector<double> calcium() const;

    /// ParaView files <dir>/<name>_<index>.pvtu (+ .vtu per rank) of the given nodal fields
    /// at simulated time `time` [s]; returns the .pvtu name.
    std::string write(const std::string &dir, const std::string &name, unsigned int index, double time,
                      const std::vector<std::pair<std::string, const std::vector<double> *>> &fields) const;

    /// For fields on other finite-element spaces of the same mesh (force generation).
    const DistributedMesh       &distributed_mesh() const { return *domain; }
    const dealii::DoFHandler<3> &dofs() const { return space->dofs(); }
    const dealii::MappingFE<3>  &fe_mapping() const { return space->mapping(); }
    const dealii::IndexSet      &owned_dofs() const { return space->owned(); }
    /// Deformation gradient of a locally owned cell (uniform, or from the displacement field).
    const Tensor<2, 3> &deformation(const dealii::Triangulation<3>::cell_iterator &cell) const
    {
      return cell_F.empty() ? parameters.F : cell_F[cell->active_cell_index()];
    }
    using FibreFrame = std::array<Tensor<1, 3>, 3>;
    /// The fibre frame at the points of `quadrature` in the locally owned cells: the uniform one
    /// of the parameters, or the case's (FibreField: its rule at the point where the case has
    /// one). Entry active_cell_index * n_q + q. The frames are constant in the reference
    /// configuration, which every assembly integrates over: they are evaluated once per rule.
    const std::vector<FibreFrame> &fibre_frames(const dealii::Quadrature<3> &quadrature) const;
    /// The field as a deal.II vector with ghost entries (for cell-wise evaluation); with
    /// `for_output`, values not yet reached (infinite) become -1 for ParaView.
    void ghosted(const std::vector<double> &field, dealii::PETScWrappers::MPI::Vector &out,
                 bool for_output) const;

  private:
    /// The case geometry (empty: a slab).
    const TetMesh                &mesh() const { return domain->mesh(); }
    const dealii::FESystem<3>    &fe() const { return space->fe(); }
    const dealii::MappingFE<3>   &mapping() const { return domain->mapping(); }
    const dealii::DoFHandler<3>  &dof_handler() const { return space->dofs(); }
    const dealii::IndexSet       &owned() const { return space->owned(); }
    const dealii::IndexSet       &relevant() const { return space->relevant(); }
    const dealii::parallel::fullydistributed::Triangulation<3> &triangulation() const { return domain->triangulation(); }
    /// d^n as a P1 vector (owned entries with ghosts), for the output.
    void displacement_vector(dealii::PETScWrappers::MPI::Vector &out) const;

    /// The integrals of the reference configuration that every assembly scales (reference).
    void integrate_reference();
    void assemble(double dt);
    /// Matrices, stimulus load and preconditioner from the current deformation.
    void rebuild_operators();
    void gather_potential();

    MPI_Comm                                    comm;
    MonodomainParameters                        parameters;
    Timers                                     &timers;
    std::unique_ptr<DistributedMesh>            domain;
    std::unique_ptr<SimplexSpace>               space;
    dealii::PETScWrappers::MPI::SparseMatrix    system_matrix, mass_matrix;
    dealii::PETScWrappers::MPI::Vector          v, rhs, work, lumped_mass;
    dealii::PETScWrappers::MPI::Vector          previous_v; ///< v^{n-1}: CG's initial guess extrapolates

    /// b_i = integral of J shape(x) phi_i: the applied current's load per unit amplitude,
    /// integrated at quadrature points so that the delivered charge does not depend on
    /// where the nodes fall.
    dealii::PETScWrappers::MPI::Vector          stimulus_load;
    /// What every assembly needs of the locally owned cells, per cell in iteration order. All
    /// terms are integrated over the reference configuration, which does not move, and the
    /// deformation enters per cell through F and J (assemble()): so the mass matrices, the
    /// derivatives ∇φ_j · a along each direction a of the fibre frame at each quadrature point,
    /// and the stimulus load without J are integrated once, at set-up.
    struct ReferenceIntegrals
    {
      unsigned int                                 n = 0, n_q = 0;
      std::vector<dealii::types::global_dof_index> dofs;        ///< n per cell
      std::vector<double>                          mass;        ///< n x n per cell
      std::vector<double>                          derivatives; ///< n_q x 3 x n per cell
      std::vector<double>                          weights;     ///< n_q per cell
      std::vector<double>                          load;        ///< n per cell
    } reference;
    /// The cells' blocks into system_matrix and mass_matrix, by COO (no row searches).
    std::unique_ptr<CellMatrix>                 system_cells, mass_cells;
    std::unique_ptr<dealii::PETScWrappers::PreconditionBase> preconditioner;
    std::unique_ptr<IonicModel>                 ionic;
    std::unique_ptr<StateArrays>                states;
    std::vector<CellType>                       cell_types;
    std::vector<double>                         v_mV, I_ion, I_app_shape, I_stim;
    std::vector<Point<3>>                       points;
    FibreField                                  fibres;
    /// fibre_frames() of each rule asked for (its points), filled at the first request (a list:
    /// a new rule leaves the frames handed out before in place).
    mutable std::list<std::pair<std::vector<Point<3>>, std::vector<FibreFrame>>> frame_cache;
    std::vector<Tensor<2, 3>>                   cell_F;       ///< per active cell; empty: uniform F
    /// Where mesh vertex v is in local_vertices() (v must be one of them).
    std::size_t local_index(unsigned int v) const;

    std::vector<unsigned int>                   own_vertices; ///< local_vertices()
    /// The last displacement d^n at local_vertices() (empty without mechanics), written with the
    /// fields as a P1 vector so that ParaView can warp them by it.
    std::vector<double>                         vertex_displacement;
    std::unique_ptr<SimplexSpace>               displacement_space; ///< P1 vectors, for d^n
    Stimulus                                 stimulus;
    double                                      dt = 0; ///< substep
    unsigned int                                substeps = 1;
    unsigned int                                iterations = 0;
    unsigned long                               all_iterations = 0, solves = 0;
  };
} // namespace heart::ep
