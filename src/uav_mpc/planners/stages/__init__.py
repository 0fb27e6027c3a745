"""Stages: the ordered steps of one planning step after its problem is built.

A stage is a class built once per planner, ``Stage(planner)``, with a method
``run(step) -> None`` that reads and updates the step's data (:class:`..step.StepData`); a
stage that calls ``step.end(plan)`` ends the step. :data:`..pipeline.STAGES` lists them in the
order they run.
"""
