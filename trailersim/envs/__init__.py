"""Gymnasium environments: ``import trailersim.envs`` registers ``trailersim/TrailerTracking-v0``.

    import gymnasium, trailersim.envs
    env = gymnasium.make("trailersim/TrailerTracking-v0", scenario="scenarios/circle_r2.toml")

See :mod:`trailersim.envs.tracking` for the spaces, the reward and the options.
"""

from gymnasium.envs.registration import register, registry

ENV_ID = "trailersim/TrailerTracking-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="trailersim.envs.tracking:TrailerTrackingEnv")
