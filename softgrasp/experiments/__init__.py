"""The experiments: the paper's and those beyond it, the resumable runner, and their summaries.

- ``assembly``: the noise (Sec. 3.1, Table 1, Fig. 5), complete-system (Sec. 3.2, Table 2) and
  noise-sweep trials as ``runner.TrialSpec`` lists, their shared noise series and results files;
- ``repeatability``: footnotes 1-2, the noise scenario's mean pre-grasp poses X_bar;
- ``delta_study``: Algorithm 1's rotation step Delta against accuracy and time;
- ``grasp_tolerance``: grasps alone under pose noise, each hand's window;
- ``finger_classifier``, ``mask_ablation``: training and scoring the finger masks, Algorithm 2 by mask;
- ``strips``: the sensor's view after every stage of one trial (Fig. 3b);
- ``sensitivity``: S and SI with the soft hand's least-known parameters at half and double;
- ``capture_map``: which misalignments each hand still inserts, its in-hand pose known exactly;
- ``runner``: resumable, parallel, deterministic execution into CSV rows;
- ``tables``, ``scoring``: Markdown summaries (outcome classes, rates, Wilson intervals and the
  paper's own numbers: ``softgrasp.results``), and scoring estimates against simulator truth;
- ``reproduce``: every experiment by name, as ``softgrasp reproduce`` runs them.
"""

#: Experiments of ``softgrasp reproduce``, by name.
NAMES = (
    "scene",
    "repeatability",
    "delta",
    "noise",
    "complete",
    "strips",
    "capture",
    "sweep",
    "sensitivity",
)
#: What ``--experiment all`` runs, in order. The sweep (100 physics trials per configuration) and
#: the soft hand's sensitivity study (720 trials) are left out: each runs as its own command after
#: ``all`` (see the Makefile's ``reproduce`` target).
ALL = ("scene", "repeatability", "delta", "noise", "complete", "strips", "capture")
