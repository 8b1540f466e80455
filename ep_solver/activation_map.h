#pragma once

#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace heart::ep
{
  /// Activation and repolarisation times of every node: the first upward crossing of the
  /// activation threshold, and after it the first downward crossing of the (lower)
  /// repolarisation threshold, each interpolated linearly in time between the two steps that
  /// bracket it. Not yet crossed: +infinity. A repolarisation threshold near the 90 % level
  /// keeps the epicardial notch, which can dip below the activation threshold, from counting.
  class ActivationMap
  {
  public:
    ActivationMap(std::size_t n_nodes, double activation_threshold, double repolarisation_threshold)
      : up_threshold(activation_threshold)
      , down_threshold(repolarisation_threshold)
      , activation(n_nodes, std::numeric_limits<double>::infinity())
      , repolarisation(n_nodes, std::numeric_limits<double>::infinity())
    {}

    /// The potential went from `before` at t to `after` at t + dt.
    void update(double t, double dt, const double *before, const double *after)
    {
      constexpr double never = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < activation.size(); ++i)
        {
          if (activation[i] == never)
            {
              if (before[i] < up_threshold && after[i] >= up_threshold)
                activation[i] = t + dt * (up_threshold - before[i]) / (after[i] - before[i]);
            }
          else if (repolarisation[i] == never && before[i] >= down_threshold && after[i] < down_threshold)
            repolarisation[i] = t + dt * (down_threshold - before[i]) / (after[i] - before[i]);
        }
    }

    const std::vector<double> &activation_times() const { return activation; }
    const std::vector<double> &repolarisation_times() const { return repolarisation; }
    /// Continues from the times of a checkpoint (one pair per node).
    void restore(std::vector<double> activation_times, std::vector<double> repolarisation_times)
    {
      if (activation_times.size() != activation.size() || repolarisation_times.size() != repolarisation.size())
        throw std::invalid_argument("ActivationMap::restore: " + std::to_string(activation_times.size()) +
                                    " times for " + std::to_string(activation.size()) + " nodes");
      activation     = std::move(activation_times);
      repolarisation = std::move(repolarisation_times);
    }

  private:
    double              up_threshold, down_threshold;
    std::vector<double> activation, repolarisation;
  };
} // namespace heart::ep
