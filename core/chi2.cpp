#include "core/chi2.h"

#include <boost/math/distributions/chi_squared.hpp>

namespace rolab {

double chi2Quantile(double p, double dof) {
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

std::pair<double, double> aneesBounds(std::size_t runs, int dim, double confidence) {
  const double n = static_cast<double>(runs);
  const double dof = n * dim;
  return {chi2Quantile(0.5 * (1.0 - confidence), dof) / n, chi2Quantile(0.5 * (1.0 + confidence), dof) / n};
}

}  // namespace rolab
