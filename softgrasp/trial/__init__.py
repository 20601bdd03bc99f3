"""One block-assembly trial, decided by physics: its world, the grasp, the in-hand stage, the
insertion, and ``run.run_trial`` that strings them together into a ``record.TrialRecord``
(what a trial is asked to do, its configurations, scenarios, outcomes and input checks:
``softgrasp.configs``).

- ``world``: ``AssemblyWorld`` (robot, bricks, stud clutch) and the noise scenario's placements;
- ``grasp``: known grasp poses X_EO, planning and executing a grasp, its ``GraspResult``;
- ``inhand``: presenting the held block to the sensor and Algorithm 2 on the robot (HI, SI);
- ``insertion``: the carry, the guarded descent on X_bar_1^0, the press and the lift;
- ``record``: the trial record and its JSON and CSV forms;
- ``run``: ``run_trial``.
"""
