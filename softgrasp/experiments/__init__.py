"""The experiments: the paper's and those beyond it, the resumable runner, and their summaries.

- ``assembly``: the noise (Sec. 3.1, Table 1, Fig. 5), complete-system (Sec. 3.2, Table 2) and
  noise-sweep trials as ``runner.TrialSpec`` lists, their shared noise series and results files;
- ``repeatability``: footnotes 1-2, the noise scenario's mean pre-grasp poses X_bar;
- ``plane_residuals``: the simulated Kinect against real frames' plane residuals, its fixed
  pattern, and footnote 2 across the sensor's temporal share (experiment ``sensor``);
- ``delta_study``: Algorithm 1's rotation step Delta against accuracy and time;
- ``grasp_tolerance``: grasps alone under pose noise, each hand's window;
- ``finger_classifier``, ``mask_ablation``: training and scoring the finger masks, Algorithm 2 by mask;
- ``strips``: the sensor's view after every stage of one trial (Fig. 3b);
- ``sensitivity``: S and SI with the soft hand's least-known parameters at half and double, and
  every configuration with the arm's least-known error parameters at the ends of their ranges;
- ``error_budget``: the complete system's placement error at the press, by source;
- ``capture_map``: which misalignments each hand still inserts, its in-hand pose known exactly;
- ``inair``: dual-arm assembly in the air (the paper's future work), table 3;
- ``runner``: resumable, parallel, deterministic execution into CSV rows;
- ``tables``, ``scoring``: Markdown summaries (outcome classes, rates, Wilson intervals and the
  paper's own numbers: ``softgrasp.results``), and scoring estimates against simulator truth;
- ``provenance``: the version and code fingerprint each result carries, to tell stale rows;
- ``summary``: the README's results at a glance, built from the results;
- ``reproduce``: every experiment by name, as ``softgrasp reproduce`` runs them.
"""

#: What ``--experiment all`` (``make reproduce``) runs, in order: the paper's results, then the
#: README's results at a glance built from them.
ALL = (
    "scene",
    "repeatability",
    "sensor",
    "delta",
    "noise",
    "complete",
    "strips",
    "real",
    "summary",
)
#: What ``--experiment studies`` (``make studies``) runs: beyond the paper. The sensitivity study
#: compares with the noise and complete rows, so it runs after ``all``.
STUDIES = ("capture", "sweep", "sensitivity", "budget", "inair")
#: Experiments of ``softgrasp reproduce``, by name: the paper's, then the studies.
NAMES = ALL + STUDIES
