"""Estimators: how the raw measurements become the state a controller sees.

Each is a filter with ``predict(...)`` (propagate under the applied command or
the odometry over ``dt``) and ``update(...)`` (take a measurement), its state
and covariance visible. Chosen by name in the scenario's ``[estimator]``:

- hitch angles (:mod:`~trailersim.control.estimators.hitch`): ``raw``,
  ``observer``, ``kalman``;
- robot pose (:mod:`~trailersim.control.estimators.pose`): ``raw``,
  ``dead_reckoning``, ``ekf``.
"""
