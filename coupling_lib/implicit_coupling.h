#pragma once

#include "coupling.h"

#include <deque>
#include <functional>
#include <string>
#include <vector>

namespace heart::coupling
{
  enum class Acceleration
  {
    constant, ///< x+ = x + omega r
    aitken,   ///< dynamic omega (Irons-Tuck / Kuettler-Wall 2008)
    iqn_ils   ///< interface quasi-Newton, inverse Jacobian by least squares (Degroote et al. 2009)
  };

  struct ImplicitSettings
  {
    double       absolute_tolerance = 1e-10;
    double       relative_tolerance = 1e-8; ///< of |G(x)|
    unsigned int max_iterations     = 50;
    double       omega              = 0.5; ///< constant relaxation, first Aitken step
    Acceleration acceleration       = Acceleration::aitken;
    /// IQN-ILS with reuse: the difference columns of the last q steps make the least squares of
    /// a step's first update (after Degroote, Vierendeels 2011, Comput Struct 89:1011, who keep
    /// them for all updates), so that it is a quasi-Newton update too.
    unsigned int reuse_steps = 0;

    static Acceleration parse_acceleration(const std::string &name);
  };

  /// Fixed-point acceleration for x = G(x) inside one time step, on vectors distributed
  /// over `comm` (norms and dot products are global).
  class FixedPointAccelerator
  {
  public:
    FixedPointAccelerator(const ImplicitSettings &settings, MPI_Comm comm);
    /// Forgets the history of the previous time step.
    void start_step();
    /// Residual r = G(x) - x; true when |r| <= absolute + relative |G(x)|.
    bool converged(const std::vector<double> &x, const std::vector<double> &gx);
    /// The next iterate from x_k and G(x_k).
    std::vector<double> next(const std::vector<double> &x, const std::vector<double> &gx);
    double              residual_norm() const { return last_norm; }
    /// The difference columns the next steps reuse (IQN-ILS), flattened for a checkpoint, and
    /// back: a restarted run's first update is then the uninterrupted run's. For accelerators
    /// whose every rank holds all of x (a distributed x would need ids).
    std::vector<double> history() const;
    void                restore_history(const std::vector<double> &flat);

  private:
    double dot(const std::vector<double> &a, const std::vector<double> &b) const;
    std::size_t global_size(std::size_t local) const;

    ImplicitSettings                 settings;
    MPI_Comm                         comm;
    double                           omega = 0, last_norm = 0;
    std::vector<double>              previous_r, previous_gx;
    std::vector<std::vector<double>> dr, dgx; ///< IQN-ILS differences of this step, newest first
    /// Those of the last reuse_steps steps, newest step first.
    std::deque<std::pair<std::vector<std::vector<double>>, std::vector<std::vector<double>>>> earlier;
  };

  /// The per-step iteration protocol of an implicitly coupled pair. The driver owns the
  /// convergence check and the acceleration and tells the follower after each iteration,
  /// on a scalar control channel (driver -> follower), whether the step is done.
  class ImplicitCoupling
  {
  public:
    /// Checkpoint hooks: `save` at the start of the step, `restore` before every repeat.
    struct Hooks
    {
      std::function<void()> save    = [] {};
      std::function<void()> restore = [] {};
    };

    /// `distributed`: x holds this rank's share of a distributed vector (norms are summed
    /// over the program's ranks); otherwise every rank holds all of x (scalar channels).
    ImplicitCoupling(Coupling &coupling, const std::string &control_channel,
                     const ImplicitSettings &settings, bool distributed = false);

    /// Driver: iterates x = G(x), where `G(x, iteration)` does the exchanges with the
    /// follower. Returns the iterations used; x holds the last iterate, the one both sides
    /// computed with. Throws
    /// CouplingError after max_iterations.
    unsigned int drive(long step, std::vector<double> &x,
                       const std::function<std::vector<double>(const std::vector<double> &, int)> &G,
                       const Hooks &hooks);

    /// Follower: calls `respond(iteration)` (its exchanges with the driver) until the
    /// driver reports convergence. Returns the iterations used.
    unsigned int follow(long step, const std::function<void(int)> &respond, const Hooks &hooks);

    /// The driver's acceleration history (FixedPointAccelerator::history).
    std::vector<double> history() const { return accelerator.history(); }
    void restore_history(const std::vector<double> &flat) { accelerator.restore_history(flat); }

  private:
    Coupling             &coupling;
    std::string           control;
    ImplicitSettings      settings;
    FixedPointAccelerator accelerator;
  };
} // namespace heart::coupling
