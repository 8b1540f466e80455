#pragma once

#include "monodomain.h"
#include "rdq20_mean_field.h"

#include <deal.II/base/parameter_handler.h>

#include <string>
#include <vector>

namespace heart
{
  class CheckpointWriter;
  class CheckpointReader;
}

namespace heart::ep
{
  /// The "Force generation" parameters of ep_solver.
  struct ForceGenerationSettings
  {
    bool            enabled = false;
    Rdq20Parameters parameters;
    /// delta_SL of the regularisation = this factor times the mean cell diameter.
    double radius_factor = 1.0;
    bool   steady_start  = true; ///< start from the steady state at the initial Ca, else all-N rest

    /// Declares the entries in the current subsection (Force generation).
    static void declare(dealii::ParameterHandler &prm);
    /// Reads them; a bad preset or override is an InputError naming `file` and the key.
    static ForceGenerationSettings parse(dealii::ParameterHandler &prm, const std::string &file);
  };

  /// Force generation on the ventricle (reference paper sec. 2.3 and step 2 of sec. 3.1): the
  /// sarcomere length regularised by eq. (sl), -delta_SL^2 ΔSL + SL = SL0 sqrt(I4f) with
  /// homogeneous Neumann conditions (P1, CG + BoomerAMG, matrix and preconditioner built
  /// once in the reference configuration), and RDQ20-MF at every mesh vertex (the P1 nodes)
  /// driven by Ca_i of the ionic model at that vertex.
  class ForceGeneration
  {
  public:
    ForceGeneration(const Monodomain &monodomain, const ForceGenerationSettings &settings, MPI_Comm comm,
                    Timers &timers);

    /// SL^n from the deformation the monodomain holds now (I4f = |F f0|^2); `deformed` false
    /// means the deformation did not change since the last call, so no solve is needed.
    void update_sarcomere_length(bool deformed);
    /// Forgets the length history (SL^{n-1} = SL^n): the first displacement received is the
    /// initial state, not a motion.
    void forget_length_history() { SL_old = SL; }
    /// Every node starts from this state (a prepaced sarcomere), with T_act and K_act at its SL.
    void set_uniform_state(const Rdq20State &state);
    const Rdq20MeanField &mean_field() const { return model; }
    /// The sarcomere states, SL^n, SL^{n-1}, T_act and K_act of the owned nodes into a
    /// checkpoint and back, by partition-independent node ids.
    void save(CheckpointWriter &out) const;
    void restore(const CheckpointReader &in);
    /// Eq. (activation-time-discrete): s^{n+1} from s^n with Ca^{n+1} (the monodomain's calcium
    /// now), SL^n and (SL^n - SL^{n-1}) / dt; then T_act^{n+1} and K_act^{n+1}.
    void step(double dt);

    /// At the locally owned P1 nodes: active tension [Pa], active stiffness [Pa] (tension per
    /// unit fibre strain of the attached cross-bridges), sarcomere length [µm].
    const std::vector<double> &tension() const { return T_act; }
    const std::vector<double> &stiffness() const { return K_act; }
    const std::vector<double> &sarcomere_length() const { return SL; }
    /// Positions of the locally owned P1 nodes.
    const std::vector<Point<3>> &nodes() const { return points; }
    /// Mean and maximum over all nodes of a P1 field (collective).
    std::pair<double, double> mean_and_max(const std::vector<double> &field) const;
    /// A P1 field at the monodomain's nodes (linear interpolation), for its output files.
    std::vector<double> on_monodomain_nodes(const std::vector<double> &field) const;
    /// The P1 nodes' space: owned and locally relevant (owned and ghost) nodes.
    const dealii::DoFHandler<3> &dofs() const { return dof_handler; }
    const dealii::IndexSet      &owned_nodes() const { return owned; }
    const dealii::IndexSet      &relevant_nodes() const { return relevant; }
    unsigned int last_substeps() const { return substeps; }
    unsigned int last_iterations() const { return iterations; }
    double       radius() const { return delta; }

  private:
    void assemble_regularisation();
    /// The right-hand side SL0 sqrt(I4f) tested with the P1 basis.
    void assemble_stretch();
    /// The owned entries of a P1 vector as a std::vector.
    std::vector<double> owned_values(const dealii::PETScWrappers::MPI::Vector &v) const;

    const Monodomain                             &monodomain;
    ForceGenerationSettings                       settings;
    Rdq20MeanField                                model;
    MPI_Comm                                      comm;
    Timers                                       &timers;
    SimplexSpace                                  space; ///< P1 on the monodomain's mesh
    const dealii::FESystem<3>                    &fe;
    const dealii::DoFHandler<3>                  &dof_handler;
    const dealii::IndexSet                       &owned, &relevant;
    dealii::PETScWrappers::MPI::SparseMatrix      matrix;
    dealii::PETScWrappers::MPI::Vector            solution, rhs;
    dealii::PETScWrappers::PreconditionBoomerAMG amg;
    std::vector<dealii::types::global_dof_index> monodomain_dof; ///< per owned P1 node
    std::vector<Point<3>>                         points;
    std::vector<Rdq20State>                       states;
    std::vector<double>                           SL, SL_old, T_act, K_act;
    double                                        delta      = 0;
    unsigned int                                  substeps   = 0;
    unsigned int                                  iterations = 0;
  };
} // namespace heart::ep
