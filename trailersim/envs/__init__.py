"""Gymnasium environments: ``import trailersim.envs`` registers them.

- ``trailersim/TrailerTracking-v1`` (:mod:`trailersim.envs.v1`): the one to learn on. A reward under
  which failing never pays, observations without jumps, ``action_repeat``, a default scenario, start
  randomisation and a native vector environment (:mod:`trailersim.envs.vector`)::

      import gymnasium, trailersim.envs
      env = gymnasium.make("trailersim/TrailerTracking-v1")
      envs = gymnasium.make_vec("trailersim/TrailerTracking-v1", num_envs=64,
                                vectorization_mode="vector_entry_point")

- ``trailersim/TrailerTracking-v0`` (:mod:`trailersim.envs.tracking`): version 0.2's, kept as it was.
"""

from gymnasium.envs.registration import register, registry

from trailersim.envs.v1 import MAX_EPISODE_STEPS

ENV_ID = "trailersim/TrailerTracking-v0"
ENV_ID_V1 = "trailersim/TrailerTracking-v1"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="trailersim.envs.tracking:TrailerTrackingEnv")
if ENV_ID_V1 not in registry:
    register(
        id=ENV_ID_V1,
        entry_point="trailersim.envs.v1:TrailerTrackingV1Env",
        vector_entry_point="trailersim.envs.vector:TrailerTrackingVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
