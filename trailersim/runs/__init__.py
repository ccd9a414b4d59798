"""Running experiments: one scenario, and batches of them.

- :mod:`~trailersim.runs.single`: a scenario on one or both engines, its summary and files.
- :mod:`~trailersim.runs.sweep`: the sweep file format and a batch's list of runs.
- :mod:`~trailersim.runs.execute`: one run of a batch in a worker, as table rows.
- :mod:`~trailersim.runs.backends`: the process pool and Ray.
- :mod:`~trailersim.runs.store`: the resume store.
- :mod:`~trailersim.runs.batch`: a whole batch.
"""
