"""The control stack between the sensors and the plant, free of any engine.

Each control step: the potentiometer readings pass the hitch-angle estimator
(:mod:`~trailersim.control.observer`), the controller
(:mod:`~trailersim.control.vltm`: reference generation, VLTM and the input
map) proposes ``(v0, ω0)``, and the safety layer
(:mod:`~trailersim.control.safety`) scales and rate-limits the proposal into
the command the plant gets. :mod:`~trailersim.control.params` holds the
settings of the scenario's ``[controller]`` table.
"""
