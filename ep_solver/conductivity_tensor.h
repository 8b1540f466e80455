#pragma once

#include <deal.II/base/tensor.h>

#include <array>

namespace heart::ep
{
  using dealii::Tensor;

  /// Monodomain conductivities along the fibre, sheet and sheet-normal directions [S/m]
  /// (docs/architecture.md, slips in the reference paper: sigma_l along the fibres, sigma_t along the sheets, sigma_n normal).
  struct Conductivities
  {
    double longitudinal, transversal, normal;
  };

  /// The reference paper's eq. (conductivity): D_m = sum_i sigma_i (F a_i (x) F a_i)/|F a_i|^2
  /// over a = f0, s0, n0, i.e. conduction along the deformed fibre frame.
  inline Tensor<2, 3> conductivity_tensor(const Conductivities &sigma,
                                          const Tensor<2, 3>   &F,
                                          const Tensor<1, 3>   &f0,
                                          const Tensor<1, 3>   &s0,
                                          const Tensor<1, 3>   &n0)
  {
    Tensor<2, 3> D;
    const std::pair<double, Tensor<1, 3>> terms[] = {
      {sigma.longitudinal, F * f0}, {sigma.transversal, F * s0}, {sigma.normal, F * n0}};
    for (const auto &[s, a] : terms)
      D += s * dealii::outer_product(a, a) / a.norm_square();
    return D;
  }

  /// The diffusion tensor of the monodomain in the reference configuration, J F^-1 D_m F^-T
  /// (the geometric mechano-electric feedback of the reference paper's eq. (monodomain)).
  inline Tensor<2, 3> reference_diffusion_tensor(const Conductivities &sigma,
                                                 const Tensor<2, 3>   &F,
                                                 const Tensor<1, 3>   &f0,
                                                 const Tensor<1, 3>   &s0,
                                                 const Tensor<1, 3>   &n0)
  {
    const Tensor<2, 3> F_inv = dealii::invert(F);
    return dealii::determinant(F) * F_inv * conductivity_tensor(sigma, F, f0, s0, n0) *
           dealii::transpose(F_inv);
  }

  /// The same tensor in the reference fibre frame: J F^-1 D_m F^-T = sum_i w_i a_i (x) a_i with
  /// w_i = J sigma_i / |F a_i|^2, because F^-1 (F a_i) = a_i. The assembly weighs the derivatives
  /// along a_i with these, instead of forming and inverting tensors per point.
  inline std::array<double, 3> reference_direction_weights(const Conductivities &sigma,
                                                           const Tensor<2, 3>   &F,
                                                           const Tensor<1, 3>   &f0,
                                                           const Tensor<1, 3>   &s0,
                                                           const Tensor<1, 3>   &n0)
  {
    const double J = dealii::determinant(F);
    return {{J * sigma.longitudinal / (F * f0).norm_square(), J * sigma.transversal / (F * s0).norm_square(),
            J * sigma.normal / (F * n0).norm_square()}};
  }
} // namespace heart::ep
