#pragma once

#include "case_valves.h"
#include "cell_matrix.h"
#include "fluid_parameters.h"
#include "low_rank_operator.h"
#include "newton_solver.h"
#include "riis_valve.h"
#include "simplex_space.h"
#include "timers.h"
#include "vms_les_element.h"

#include <deal.II/base/function_parser.h>
#include <deal.II/lac/petsc_vector.h>

#include <array>
#include <map>
#include <memory>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;
}

namespace heart::mechanics
{
  /// The blood-flow block of mechanics_fsi_solver: incompressible Navier–Stokes in ALE form with
  /// VMS-LES on P1-P1 tetrahedra (VmsLesElement), BDF1, backflow-stabilised Neumann sections,
  /// no-slip walls moving with the mesh, prescribed velocities, and a prescribed mesh motion
  /// d_ALE(x, t) (ale_solver's channel joins here later). It assembles its residual and
  /// Jacobian into a system it is handed; the driver owns Newton and the time loop.
  class FluidDynamics : public NonlinearBlock
  {
  public:
    FluidDynamics(const SimplexSpace &space, const FluidParameters &parameters, Timers &timers);

    /// u = u0(x, 0) at every vertex (an initial condition); also u^n.
    void set_velocity(dealii::Function<3> &u0);
    /// The cells' DoFs, cell after cell (the pattern of the block's CellMatrix).
    const std::vector<dealii::types::global_dof_index> &cell_dofs() const { return dofs; }
    unsigned int                                        dofs_per_cell() const { return VmsLesElement::n_dofs; }

    /// Starts step n+1 at time t: u^n is the last solution, the mesh moves to d_ALE(t)
    /// (u_ALE = (d_ALE^{n+1} - d_ALE^n)/Δt), the extrapolated state of the semi-implicit scheme
    /// is u^n, and the Dirichlet values of t go into the iterate (Newton then solves for
    /// homogeneous increments).
    void begin_step(double t);
    /// Residual (and with a matrix the Jacobian) at the current iterate; Dirichlet rows are zero
    /// (in the matrix, the identity scaled by the mean diagonal: CellMatrix::finish). Returns |R|. An inverted element or a non-finite residual
    /// throws, naming where.
    double assemble(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian) override;
    /// The cells' residuals (and Jacobian blocks) added to a system where `placement` puts them,
    /// without the end of the assembly (a monolithic system ends it once for all its blocks).
    /// Returns why a cell was rejected (an inverted element), or nothing.
    std::string add_cells(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                          const BlockPlacement &placement);
    /// "at t = ... s", for the messages of an assembly's end.
    std::string when() const;
    /// The DoFs with Dirichlet rows (walls, prescribed velocities) this rank owns.
    const std::vector<PetscInt> &dirichlet_dofs() const { return dirichlet; }
    /// Sets owned entries of the iterate (the interface velocities a monolithic FSI derives
    /// from the wall's displacement).
    void impose(const std::vector<PetscInt> &owned_dofs, const std::vector<double> &values);
    /// d_ALE^{n+1} at each cell's vertices (cell k, vertex v at 4k + v): ale_solver's (call it
    /// before begin_step), or the prescribed Mesh motion's (begin_step calls it); also
    /// u_ALE = (d_ALE^{n+1} - d_ALE^n) / Δt.
    void set_mesh_displacement(const std::vector<dealii::Tensor<1, 3>> &d);
    /// The cells this rank assembles (in the order of cell_dofs()).
    const std::vector<dealii::DoFHandler<3>::active_cell_iterator> &local_cells() const { return cells; }
    void   update(const dealii::PETScWrappers::MPI::Vector &increment) override;
    double solution_norm() const override { return u.l2_norm(); }
    /// The last solve's state is the new u^n.
    void accept_step();
    /// u^n into a checkpoint, by partition-independent DoF ids, and back at time t (the
    /// prescribed mesh motion, which the block then stands at, is evaluated there).
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in, double t);

    /// The valves' resistive term (RIIS), per cell of their band: rebuilt when a valve or the
    /// mesh has moved. Returns the number of cells in the band on all ranks.
    /// With opening rates (one per valve; empty: none), the valves' velocity u_Γ too.
    unsigned long update_valve_band(const std::vector<RiisValve> &valves, const std::vector<double> &rates = {});
    /// d_ALE at points X of the reference domain: the prescribed Mesh motion's, or ale_solver's
    /// interpolated from the cell that holds each point (collective; the cells that hold a point
    /// set are located once and kept).
    std::vector<Point3> mesh_displacement_at(const std::vector<Point3> &X) const;
    bool                moving_mesh() const { return !p.mesh_motion.empty() || lifted; }
    /// The mean pressure in a control volume (its quadrature points in the current
    /// configuration) [Pa]; a sphere that holds none of them is a RunError naming it.
    double mean_pressure_in(const CaseControlVolume &volume) const;

    /// p_N of a section whose pressure comes from outside [Pa].
    void set_section_pressure(unsigned int id, double pressure) { section_pressure[id] = pressure; }
    /// The sections `ids` share the pressure of a 0D model [Pa], implicit in the step:
    /// p = p0 + Z (F - F0), F the outward flux Σ ∫ (u - u_ALE)·n over them at the solution, F0
    /// the flux p0 was computed for [m^3/s], Z = dp/dF >= 0 [Pa s/m^3] (the pulmonary veins'
    /// R + L/Δt). The Jacobian then carries Z b bᵀ, b_i = ∫ N_i·n over the sections
    /// (low_rank()), and p follows every iterate. Z < 0, a non-finite value or a section already
    /// in another group is a RunError; no sections, nothing.
    void set_section_pressure(const std::vector<unsigned int> &ids, double p0, double Z, double F0);
    /// The sections' impedance term of the last Jacobian, in its system's layout (active when
    /// some Z > 0). assemble() zeroes the block's own Dirichlet rows in it; a system that adds
    /// the block's cells with add_cells() zeroes its constrained rows (constrain()).
    LowRankTerm &low_rank() { return impedance; }

    /// ∫ (u - u_ALE)·n over the faces with boundary id `id` (outward n) [m^3/s].
    double flow_rate(unsigned int id) const;
    /// The same summed over the sections `ids`.
    double flow_rate(const std::vector<unsigned int> &ids) const;
    /// Mean pressure over the faces with boundary id `id` [Pa].
    double mean_pressure(unsigned int id) const;
    /// Pressure at points (located once by track(); on every rank) [Pa].
    void                track(const std::vector<dealii::Point<3>> &points);
    std::vector<double> pressure_at_points() const;
    /// The force the fluid exerts on the Force boundary [N], from the residual of the momentum
    /// equation with the boundary's velocity DoFs unconstrained (the variationally consistent
    /// traction; more accurate for P1 than integrating σn).
    std::array<double, 3> force();
    /// L2 norm of u - u_exact over the (current) domain and the largest nodal |u - u_exact|.
    std::pair<double, double> velocity_error(dealii::Function<3> &exact) const;
    /// ∫ |∇·u| dx and the fluid volume (current configuration) [m^3].
    std::pair<double, double> divergence_and_volume() const;
    /// The volume of the cells of each material in `materials` (current configuration) [m^3];
    /// collective. The chambers' 3D volumes of the left heart (tags::fluid_lv, ...).
    std::vector<double> volumes_of(const std::vector<unsigned int> &materials) const;
    /// u, p and d_ALE for ParaView; returns the .pvtu name.
    std::string write(const std::string &dir, const std::string &name, unsigned int index, double t) const;

    const dealii::PETScWrappers::MPI::Vector &solution() const { return ghosted; }
    const SimplexSpace                       &solution_space() const { return space; }
    double                                    time_step() const { return p.element.dt; }
    double                                    density() const { return p.element.density; }
    std::size_t                               n_vertices() const { return space.mesh().mesh().points.size(); }

  private:
    struct Face
    {
      unsigned int                cell;   ///< position in the cell list
      std::array<unsigned int, 3> vertex; ///< the cell's local vertices on the face
      unsigned int                id;
    };
    void find_faces();
    void find_dirichlet_dofs();
    /// The cell's current vertices X + d_ALE.
    VmsLesElement::Vertices vertices(unsigned int k) const;
    /// A DoF-ordered vector of the cell's entries of a gathered vector.
    void cell_values(const std::vector<double> &gathered, unsigned int k, VmsLesElement::Vector &out) const;
    /// Area normal of a face (outward, current configuration).
    std::array<double, 3> area_normal(const Face &face, const VmsLesElement::Vertices &x) const;
    /// DoF i (0..15) of cell k in the current iterate (plain array reads: the derived
    /// quantities run every step, and PETSc element access costs a ghost-form lookup each).
    double value(unsigned int k, unsigned int i) const { return gathered_u[positions[16 * k + i]]; }
    /// add_cells without its timer (assemble_residual times the whole assembly).
    std::string add_cell_terms(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian,
                               const BlockPlacement &placement);
    static std::string assembly_timer(const CellMatrix *jacobian);
    /// The residual with or without the Dirichlet rows zeroed.
    double assemble_residual(dealii::PETScWrappers::MPI::Vector &residual, CellMatrix *jacobian, bool constrain);

    const SimplexSpace                          &space;
    FluidParameters                              p;
    Timers                                      &timers;
    VmsLesElement                                element;
    std::vector<dealii::types::global_dof_index> dofs;      ///< 16 per cell
    std::vector<unsigned int>                    positions; ///< the same, within the relevant set
    std::vector<std::array<dealii::Point<3>, 4>> reference; ///< each cell's reference vertices
    std::vector<dealii::DoFHandler<3>::active_cell_iterator> cells;
    /// The serial mesh's vertex of each cell vertex (4k + v), for the checkpoint's d_ALE.
    const std::vector<std::uint64_t> &cell_vertex_ids() const;
    mutable std::vector<std::uint64_t> vertex_ids;
    std::vector<Face>                            faces;     ///< boundary faces with a tagged id
    std::vector<PetscInt>                        dirichlet;
    /// Owned Dirichlet DoFs: (DoF, component, reference position, is a wall).
    struct Constraint
    {
      PetscInt         dof;
      unsigned int     component;
      dealii::Point<3> x;
      bool             wall;
      double           displacement = 0; ///< a wall vertex's d_ALE component at the last step
    };
    std::vector<Constraint>            constraints;
    dealii::FunctionParser<3>          velocity, motion;
    std::map<unsigned int, std::unique_ptr<dealii::FunctionParser<1>>> pressures;
    std::map<unsigned int, double>     section_pressure; ///< p_N of the current step
    /// Sections sharing a 0D pressure p0 + Z (F - F0) (set_section_pressure).
    struct ImpedanceSections
    {
      std::vector<unsigned int> ids;
      double                    p0 = 0, Z = 0, F0 = 0;
    };
    std::vector<ImpedanceSections> impedance_sections;
    LowRankTerm                    impedance;
    /// p of each group at the current iterate into section_pressure (collective), and with a
    /// Jacobian the term Z b bᵀ placed as the cells are.
    void update_impedance_sections(const dealii::PETScWrappers::MPI::Vector &layout, bool jacobian,
                                   const BlockPlacement &placement);
    double                             time = 0;
    /// u (owned) and with ghosts; u^n and the extrapolated state, with ghosts.
    dealii::PETScWrappers::MPI::Vector u, ghosted, old, extrapolated;
    /// u (kept current with every change of u), u^n and the extrapolated state, at the relevant DoFs.
    std::vector<double>                          gathered_u, gathered_old, gathered_w;
    /// d_ALE^{n+1} and u_ALE at each cell's vertices (cell k, vertex v at 4k + v); the mesh
    /// moves in this block's own assembly, so no deal.II mesh is moved.
    std::vector<dealii::Tensor<1, 3>> displacement, mesh_velocity;
    /// A P1 vector space for d_ALE (its output, and later ale_solver's channel).
    std::unique_ptr<SimplexSpace>      motion_space;
    std::vector<PetscInt>              force_dofs[3]; ///< owned velocity DoFs of the force boundary
    std::vector<LocatedPoint> probes;
    /// A cell of the valves' band: its resistive terms, and their cell means for the element's
    /// fine scales.
    struct BandCell
    {
      unsigned int           cell;
      std::array<double, 16> M; ///< ∫ σ N_a N_b
      std::array<double, 12> F; ///< ∫ σ N_a u_Γ (valve velocity)
      double                 resistance;      ///< mean σ
      std::array<double, 3>  forcing;         ///< mean σ u_Γ
    };
    std::vector<BandCell> band; ///< sorted by cell
    bool                  lifted = false; ///< the mesh moves by ale_solver's d_ALE
    /// A point of the reference domain in an owned cell: the cell, its barycentric coordinates,
    /// and how many ranks share it (a point on a face between ranks' cells).
    struct HeldPoint
    {
      int                   cell = -1; ///< none on this rank
      std::array<double, 4> lambda{};
      double                share = 1;
    };
    /// The located point sets of mesh_displacement_at, by their points.
    mutable std::map<std::vector<Point3>, std::vector<HeldPoint>> held;
    std::vector<HeldPoint> locate_in_cells(const std::vector<Point3> &X) const;
  };
} // namespace heart::mechanics
