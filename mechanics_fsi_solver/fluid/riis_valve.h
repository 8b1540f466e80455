#pragma once

#include "case_valves.h"
#include "signed_distance.h"

#include <array>
#include <string>
#include <vector>

namespace heart::mechanics
{
  /// One valve of the Resistive Immersed Implicit Surface method (reference paper sec. 2.6,
  /// after Fedele et al. 2017): a surface Γ_k immersed in the fluid, and the resistive term
  /// (R_k/ε_k) δ_ε(φ_k) (u - u_ALE) in the momentum equation, φ_k the signed distance to Γ_k and
  /// δ_ε(y) = (1 + cos(π y/ε)) / (2ε) for |y| < ε, 0 elsewhere. The valve velocity u_Γ is
  /// neglected, as in the paper (its appendix D: quasi-static opening). The surface is
  /// Γ^closed + c d_k + d_ALE(Γ^closed): the opening coefficient c moves it between its closed
  /// and open configurations, and it follows the fluid domain.
  ///
  /// The term enters the Galerkin momentum equation only, not the VMS fine scales.
  class RiisValve
  {
  public:
    struct Parameters
    {
      double resistance     = 1e5;     ///< R_k [kg/(m s)] (paper table)
      double half_thickness = 0.75e-3; ///< ε_k [m] (paper table)
    };
    using Vertices = std::array<std::array<double, 3>, 4>;

    RiisValve(const CaseValve &valve, const Parameters &p);

    /// The paper's smoothed delta δ_ε(y) [1/m].
    static double delta(double y, double epsilon);

    /// Γ = Γ^closed + c d_k + mesh displacement (per valve vertex; empty: none).
    void move(double c, const std::vector<Point3> &mesh_displacement);
    /// How far [m] the surface of (c, mesh displacement) lies from the current one: its largest
    /// vertex distance.
    double distance_to(double c, const std::vector<Point3> &mesh_displacement) const;
    /// The closed configuration's vertices (where the mesh displacement is taken).
    const std::vector<Point3> &closed_vertices() const { return valve.closed.vertices; }
    /// The surface where it is now (the last move's), and back there (a restart).
    const std::vector<Point3> &current_vertices() const { return current; }
    void                       place(const std::vector<Point3> &vertices);

    /// Adds M_ab = ∫_cell (R/ε) δ_ε(φ) N_a N_b dx for the tetrahedron x to M (4 × 4, row-major);
    /// false (M untouched) for a cell outside the band |φ| < ε. The band is thinner than most
    /// cells: the integral subdivides the cell until its pieces are no larger than the band's
    /// thickness 2ε (at most three times, 512 pieces) and takes the exact φ at 4 points of each
    /// (5e-5 off the exact integral across a plane, tests/mechanics/test_riis_valves.cc).
    ///
    /// With an opening rate ċ and `F`, also adds F_(a,i) = ∫_cell (R/ε) δ_ε(φ) N_a u_Γ,i with the
    /// valve's velocity u_Γ = ċ d_k at the closest point of the surface (relative to the domain;
    /// the paper neglects it).
    bool add_cell_matrix(const Vertices &x, std::array<double, 16> &M, double opening_rate = 0,
                         std::array<double, 12> *F = nullptr) const;

    /// The current surface (for output).
    TriangleSurface surface() const;
    const std::string &name() const { return valve.name; }
    const Parameters  &parameters() const { return p; }

  private:
    CaseValve           valve;
    Parameters          p;
    std::vector<Point3> current;
    SignedDistance      distance;
    Point3              lower, upper; ///< the current surface's box, widened by ε

    void bound();
  };
} // namespace heart::mechanics
