"""Gymnasium environments: ``import trailersim.envs`` registers them.

- ``trailersim/TrailerTracking-v2``: the one to learn on. v1's task, loop and vector environment, with a
  reward that tells millimetres from centimetres (``error_floor_m`` 1 mm: :mod:`trailersim.envs.reward`)
  and the observation's parts scaled by their spread (``observation_scales = "spread"``:
  :mod:`trailersim.envs.scales`)::

      import gymnasium, trailersim.envs
      env = gymnasium.make("trailersim/TrailerTracking-v2")
      envs = gymnasium.make_vec("trailersim/TrailerTracking-v2", num_envs=64,
                                vectorization_mode="vector_entry_point")

- ``trailersim/TrailerTracking-v1`` (:mod:`trailersim.envs.v1`): version 0.3's, kept as it was. A reward
  under which failing never pays, observations without jumps, ``action_repeat``, a default scenario,
  start randomisation and a native vector environment (:mod:`trailersim.envs.vector`).

- ``trailersim/TrailerTracking-v0`` (:mod:`trailersim.envs.tracking`): version 0.2's, kept as it was.
"""

from gymnasium.envs.registration import register, registry

from trailersim.envs.v1 import MAX_EPISODE_STEPS

ENV_ID = "trailersim/TrailerTracking-v0"
ENV_ID_V1 = "trailersim/TrailerTracking-v1"
ENV_ID_V2 = "trailersim/TrailerTracking-v2"
V2_KWARGS = {"error_floor_m": 0.001, "observation_scales": "spread"}  # v2 against v1

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="trailersim.envs.tracking:TrailerTrackingEnv")
for _id, _kwargs in ((ENV_ID_V1, {}), (ENV_ID_V2, V2_KWARGS)):  # one class, v2 with its own settings
    if _id not in registry:
        register(
            id=_id,
            entry_point="trailersim.envs.v1:TrailerTrackingV1Env",
            vector_entry_point="trailersim.envs.vector:TrailerTrackingVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(_kwargs),
        )
