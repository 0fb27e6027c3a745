"""Row builders: each constraint family of the planning problem, one module each.

A row builder is a class built once per planner, ``Builder(planner)``, with a ``name`` and a
method ``rows(step) -> RowBlock`` (:mod:`..step`) that reads the step's data and returns its
rows without changing the planner. :data:`..pipeline.ROW_BUILDERS` lists them in the order
their rows are stacked.
"""
