#include "lifting_laws.h"

#include <cmath>
#include <limits>

namespace heart::ale
{
  namespace
  {
    /// The edges of the regular tetrahedron of unit edge from its vertex 0, as columns.
    Tensor<2, 3> regular_edges()
    {
      Tensor<2, 3> W;
      const double columns[3][3] = {{1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0}, {0.5, std::sqrt(3.0) / 6, std::sqrt(2.0 / 3)}};
      for (unsigned int c = 0; c < 3; ++c)
        for (unsigned int r = 0; r < 3; ++r)
          W[r][c] = columns[c][r];
      return W;
    }
  } // namespace

  LiftingCell::LiftingCell(const std::array<Tensor<1, 3>, 4> &x)
  {
    Tensor<2, 3> J; // columns: the edges from vertex 0
    for (unsigned int c = 0; c < 3; ++c)
      for (unsigned int r = 0; r < 3; ++r)
        J[r][c] = x[c + 1][r] - x[0][r];
    const double det = dealii::determinant(J);
    volume           = det / 6;
    if (!(det > 0))
      return;
    // ∇N_(k+1) are the rows of J⁻¹, ∇N_0 = -Σ_k ∇N_(k+1).
    const Tensor<2, 3> inverse = dealii::invert(J);
    gradients[0]               = Tensor<1, 3>();
    for (unsigned int k = 0; k < 3; ++k)
    {
      gradients[k + 1] = inverse[k];
      gradients[0] -= inverse[k];
    }
    shape = J * dealii::invert(regular_edges());
  }

  Tensor<2, 3> LiftingCell::deformation_gradient(const double *d) const
  {
    Tensor<2, 3> F = dealii::unit_symmetric_tensor<3>();
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int j = 0; j < 3; ++j)
          F[i][j] += d[3 * a + i] * gradients[a][j];
    return F;
  }

  double quality(const Tensor<2, 3> &F, const LiftingCell &cell)
  {
    const Tensor<2, 3> D   = F * cell.shape;
    const double       det = dealii::determinant(D);
    if (!(det > 0))
      return std::numeric_limits<double>::infinity();
    return D.norm_square() / (3 * std::cbrt(det * det));
  }

  Tensor<2, 3> QualityWeightedLifting::stress(const Tensor<2, 3> &F, const LiftingCell &cell)
  {
    const Tensor<2, 3> B = F * dealii::transpose(F);
    return (dealii::unit_symmetric_tensor<3>() - dealii::invert(B)) / quality(F, cell);
  }

  Tensor<2, 3> QualityWeightedLifting::quality_derivative(const Tensor<2, 3> &F, const LiftingCell &cell)
  {
    // q = |F A|² / (3 det(F A)^(2/3)): ∂|FA|²/∂F = 2 F A Aᵀ, ∂det(FA)^(2/3)/∂F = (2/3) det(FA)^(2/3) F^-T.
    const Tensor<2, 3> &A      = cell.shape;
    const Tensor<2, 3>  D      = F * A;
    const double        det    = dealii::determinant(D);
    const double        denom  = 3 * std::cbrt(det * det);
    const double        q      = D.norm_square() / denom;
    return 2 * D * dealii::transpose(A) / denom - (2.0 / 3) * q * dealii::transpose(dealii::invert(F));
  }

  bool QualityWeightedLifting::evaluate(const LiftingCell &cell, const double *d, CellSystem &out)
  {
    const Tensor<2, 3> F = cell.deformation_gradient(d);
    if (!(cell.volume > 0) || !(dealii::determinant(F) > 0))
      return false;
    const double       q    = quality(F, cell);
    const Tensor<2, 3> Binv = dealii::invert(F * dealii::transpose(F));
    const Tensor<2, 3> P    = (dealii::unit_symmetric_tensor<3>() - Binv) / q;
    const Tensor<2, 3> Q    = quality_derivative(F, cell);
    const double       V    = cell.volume;
    for (unsigned int a = 0; a < 4; ++a)
    {
      const Tensor<1, 3> Pg = P * cell.gradients[a];
      for (unsigned int i = 0; i < 3; ++i)
        out.R[3 * a + i] = V * Pg[i];
    }
    // Direction H = e_j ⊗ ∇N_b: dB = H Fᵀ + F Hᵀ, d(I - B⁻¹) = B⁻¹ dB B⁻¹, dq = Q : H,
    // dP = (1/q) B⁻¹ dB B⁻¹ - (dq / q) P.
    for (unsigned int b = 0; b < 4; ++b)
      for (unsigned int j = 0; j < 3; ++j)
      {
        Tensor<2, 3> H;
        for (unsigned int k = 0; k < 3; ++k)
          H[j][k] = cell.gradients[b][k];
        const Tensor<2, 3> dB = H * dealii::transpose(F) + F * dealii::transpose(H);
        double             dq = 0;
        for (unsigned int k = 0; k < 3; ++k)
          dq += Q[j][k] * H[j][k];
        const Tensor<2, 3> dP = (Binv * dB * Binv - dq * P) / q;
        for (unsigned int a = 0; a < 4; ++a)
        {
          const Tensor<1, 3> column = dP * cell.gradients[a];
          for (unsigned int i = 0; i < 3; ++i)
            out.K[12 * (3 * a + i) + 3 * b + j] = V * column[i];
        }
      }
    return true;
  }

  namespace
  {
    /// R = K d for a linear lifting.
    void apply_stiffness(const double *d, CellSystem &out)
    {
      for (unsigned int r = 0; r < 12; ++r)
      {
        out.R[r] = 0;
        for (unsigned int c = 0; c < 12; ++c)
          out.R[r] += out.K[12 * r + c] * d[c];
      }
    }
  } // namespace

  double VolumeStiffening::weight(const LiftingCell &cell) const
  {
    return chi == 0 ? cell.volume : cell.volume * std::pow(V0 / cell.volume, chi);
  }

  bool HarmonicLifting::evaluate(const LiftingCell &cell, const double *d, CellSystem &out) const
  {
    if (!(cell.volume > 0))
      return false;
    const double k = stiffening.weight(cell);
    out.K.fill(0);
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int b = 0; b < 4; ++b)
      {
        const double Kab = k * (cell.gradients[a] * cell.gradients[b]);
        for (unsigned int i = 0; i < 3; ++i)
          out.K[12 * (3 * a + i) + 3 * b + i] = Kab;
      }
    apply_stiffness(d, out);
    return true;
  }

  LinearElasticLifting::LinearElasticLifting(const VolumeStiffening &stiffening, double poisson_ratio)
    : stiffening(stiffening)
    , lambda(2 * poisson_ratio / (1 - 2 * poisson_ratio))
  {}

  bool LinearElasticLifting::evaluate(const LiftingCell &cell, const double *d, CellSystem &out) const
  {
    if (!(cell.volume > 0))
      return false;
    const double k = stiffening.weight(cell);
    // K_(ai)(bj) = k (μ ∇N_a·∇N_b δ_ij + μ ∂_j N_a ∂_i N_b + λ ∂_i N_a ∂_j N_b), μ = 1.
    for (unsigned int a = 0; a < 4; ++a)
      for (unsigned int b = 0; b < 4; ++b)
      {
        const Tensor<1, 3> &ga = cell.gradients[a], &gb = cell.gradients[b];
        const double        dot = ga * gb;
        for (unsigned int i = 0; i < 3; ++i)
          for (unsigned int j = 0; j < 3; ++j)
            out.K[12 * (3 * a + i) + 3 * b + j] = k * ((i == j ? dot : 0.0) + ga[j] * gb[i] + lambda * ga[i] * gb[j]);
      }
    apply_stiffness(d, out);
    return true;
  }
} // namespace heart::ale
