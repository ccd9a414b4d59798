"""The control stack between the sensors and the plant, free of any engine.

Each control step: the potentiometer readings and the localisation fixes
pass the estimators (:mod:`~trailersim.control.estimators`: hitch angles and
robot pose), the controller (:mod:`~trailersim.control.vltm`: reference
generation, VLTM and the input map; :mod:`~trailersim.control.lq_path` and
:mod:`~trailersim.control.pursuit_lq` from the literature, on what
:mod:`~trailersim.control.linear` gives them) proposes ``(v0, ω0)``, and the
safety layer (:mod:`~trailersim.control.safety`) scales and rate-limits the
proposal into the command the plant gets. :mod:`~trailersim.control.protocol`
says what a controller or a user's estimator is given and sees,
:mod:`~trailersim.control.stack` holds one run's components, and
:mod:`~trailersim.control.params` the settings of the scenario's
``[controller]`` and ``[estimator]`` tables. The built-ins are chosen by name
through the catalogue (:mod:`~trailersim.control.catalogue`); user code through
:mod:`~trailersim.control.user_code`.
"""
