#pragma once

#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

#include <array>

namespace heart::ale
{
  using dealii::Tensor;

  /// One P1 tetrahedron of a lifting problem: its four vertices (reference configuration of
  /// the lifting), from which the shape-function gradients, the volume and the map from the
  /// regular unit simplex come. The 12 DoFs are (d_x, d_y, d_z) of vertex 0, then vertex 1, ...
  struct LiftingCell
  {
    explicit LiftingCell(const std::array<Tensor<1, 3>, 4> &vertices);
    /// F = I + Σ_a d_a ⊗ ∇N_a for the cell's 12 displacement values.
    Tensor<2, 3> deformation_gradient(const double *d) const;

    std::array<Tensor<1, 3>, 4> gradients; ///< ∇N_a (reference)
    double                      volume = 0; ///< signed: not positive for an inverted or flat cell
    /// J W⁻¹: the map from the regular tetrahedron of unit edge to the cell, so that the
    /// quality below does not depend on the vertex order and is 1 for a regular cell.
    Tensor<2, 3> shape;
  };

  /// The element quality of the reference paper's lifting (sec. 2.5): q = |D|²_F / (3 det(D)^(2/3))
  /// with D = F ∇M, M the linear map from the unit simplex to the cell. The paper's unit simplex
  /// is taken as the regular one (`LiftingCell::shape`): with the right-angled one, q would
  /// depend on which vertex is the origin. q >= 1, 1 for a regular tetrahedron, and scale
  /// invariant; +inf for det D <= 0.
  double quality(const Tensor<2, 3> &F, const LiftingCell &cell);

  /// The residual (12 values) and Jacobian (12 × 12, row-major) of one cell, overwritten.
  struct CellSystem
  {
    std::array<double, 12>  R;
    std::array<double, 144> K;
  };

  /// The reference paper's nonlinear lifting (sec. 2.5, its eq. lifting; after Hoffman et al. 2011
  /// and Spühler et al. 2021): a fictitious solid with P = (1/q) (I - (F Fᵀ)⁻¹), q the quality
  /// of the current cell, which stiffens distorted cells. P(I) = 0, and at F = I it linearises to
  /// (2/q) ε(d): linear elasticity with μ = 1/q and no volumetric term. The Jacobian is exact,
  /// ∂q/∂F included.
  class QualityWeightedLifting
  {
  public:
    /// P(F) for the cell (its quality from F).
    static Tensor<2, 3> stress(const Tensor<2, 3> &F, const LiftingCell &cell);
    /// ∂q/∂F.
    static Tensor<2, 3> quality_derivative(const Tensor<2, 3> &F, const LiftingCell &cell);
    /// R_(a,i) = V (P ∇N_a)_i and its Jacobian at the cell's displacement d; false (R and K
    /// untouched) if F is not invertible with det F > 0.
    static bool evaluate(const LiftingCell &cell, const double *d, CellSystem &out);
  };

  /// The stiffening of the linear liftings by Stein, Tezduyar & Benney 2003 (J Appl Mech 70:58):
  /// the cell's stiffness is scaled by (V_0 / V)^χ, V the cell's volume in the configuration the
  /// problem is posed on and V_0 a fixed reference volume, so that small cells (the ones that
  /// invert first) deform less. χ = 0: no stiffening.
  struct VolumeStiffening
  {
    double chi = 0, V0 = 1;
    /// V (V_0 / V)^χ: the cell integral's weight.
    double weight(const LiftingCell &cell) const;
  };

  /// The harmonic extension: -div(k ∇d) = 0 per component, k the stiffening. Linear in d.
  class HarmonicLifting
  {
  public:
    explicit HarmonicLifting(const VolumeStiffening &stiffening) : stiffening(stiffening) {}
    /// R = K d and K; false for a cell with V <= 0.
    bool evaluate(const LiftingCell &cell, const double *d, CellSystem &out) const;

  private:
    VolumeStiffening stiffening;
  };

  /// The linear elastic extension (the pseudo-solid of Johnson & Tezduyar 1994, Comput Methods
  /// Appl Mech Eng 119:73): -div(k σ(d)) = 0, σ = 2 μ ε(d) + λ tr ε(d) I with μ = 1 and
  /// λ = 2ν / (1 - 2ν) from the Poisson ratio ν, k the stiffening. Unlike the harmonic one, it
  /// couples the components: a compressed cell pushes sideways. Linear in d.
  class LinearElasticLifting
  {
  public:
    LinearElasticLifting(const VolumeStiffening &stiffening, double poisson_ratio);
    /// R = K d and K; false for a cell with V <= 0.
    bool evaluate(const LiftingCell &cell, const double *d, CellSystem &out) const;

  private:
    VolumeStiffening stiffening;
    double           lambda;
  };
} // namespace heart::ale
