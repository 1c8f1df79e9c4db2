# filled in by the estimator work
