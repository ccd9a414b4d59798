"""What a run leaves behind: its summary, files, tables, plots and video.

- :mod:`~trailersim.outputs.summary`: the one summary builder (tracking, hitch,
  inputs, reference, slip, comparison).
- :mod:`~trailersim.outputs.files`: ``summary.json`` and ``ENGINE.csv``, written whole.
- :mod:`~trailersim.outputs.tables`: a batch's Parquet and CSV tables.
- :mod:`~trailersim.outputs.plots`: matplotlib figures.
- :mod:`~trailersim.outputs.video`: off-screen MuJoCo video (the only module that imports mediapy).
"""
