"""What both environments share: drawing the episode now off-screen (``render_mode="rgb_array"``), closing,
and what an episode's scenario may not declare.

A subclass sets ``render_mode``, ``_size = (width, height)`` [px], ``scenario`` and ``_renderer = None``,
and says which loop is running now (:meth:`TrailerEnvBase._live_loop`, None before the first reset).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from trailersim.scenario import Scenario


class TrailerEnvBase(gym.Env):
    """``render`` and ``close`` of ``TrailerTracking-v0`` and ``-v1``: a frame of the loop now, rendered as
    ``trailersim run --video`` renders it (the renderer made on the first call and kept while the episodes'
    train, world and path stay those it draws)."""

    def _live_loop(self) -> Any:
        """The closed loop of the episode now (None before the first reset)."""
        raise NotImplementedError

    def render(self):
        loop = self._live_loop()
        if self.render_mode != "rgb_array" or loop is None:
            return None
        from trailersim.outputs.video import FrameRenderer, VideoOptions

        sc = self.scenario
        drawn = repr((sc.physics, sc.path.pieces))  # the model and the path a renderer draws
        if self._renderer is not None and getattr(self, "_rendered", None) != drawn:
            self._renderer.close()  # a reset to another train, world or path: a renderer of its own
            self._renderer = None
        if self._renderer is None:
            width, height = self._size
            self._renderer = FrameRenderer(sc, VideoOptions(width=width, height=height))
            self._rendered = drawn
        return self._renderer.frame_of_loop(loop)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def episode_scenario(sc: Scenario) -> Scenario:
    """``sc`` for an environment's episode: its episodes end on a failure or at ``duration_s``, so a run that
    stops at its goal (``metrics.stop_at_goal_m``), which is neither, is refused (ValueError)."""
    if sc.metrics.stop_at_goal_m is not None:
        raise ValueError(
            f"{sc.source or 'scenario'}: metrics.stop_at_goal_m: expected it absent in an environment (its "
            "episodes end on a failure, terminated, or at duration_s, truncated), got "
            f"{sc.metrics.stop_at_goal_m:g}"
        )
    return sc
