"""The paper's reported numbers, for side-by-side comparison (never used to decide anything).

Source: "Using Vision for Pre- and Post-Grasping Object Localization for Soft Hands",
Table 1 (50 noise trials per configuration), Table 2 (100 complete-system trials), and
footnote 2 (repeatability of 100 pre-grasp localizations).
"""

CONFIGS = ("H", "HI", "S", "SI")

#: Table 1: counts of outcomes over 50 trials with sigma_t = 20 mm, sigma_r = 20 deg.
TABLE1_COUNTS = {
    "H": {"failure": 27, "grasp_only": 18, "assembly": 5},
    "HI": {"failure": 23, "grasp_only": 7, "assembly": 20},
    "S": {"failure": 11, "grasp_only": 26, "assembly": 13},
    "SI": {"failure": 11, "grasp_only": 9, "assembly": 30},
}
TABLE1_TRIALS = 50

#: Table 2: success rates over 100 trials of the complete system.
TABLE2_RATES = {
    "H": {"grasp": 1.00, "assembly": 0.41},
    "HI": {"grasp": 1.00, "assembly": 0.66},
    "S": {"grasp": 1.00, "assembly": 0.72},
    "SI": {"grasp": 1.00, "assembly": 0.92},
}
TABLE2_TRIALS = 100

#: Footnote 2: per-axis translation std (mm) and angle std (deg) of 100 localizations.
REPEATABILITY = {
    "left": {"translation_std_mm": (0.14, 0.46, 0.28), "angle_std_deg": 0.26},
    "right": {"translation_std_mm": (0.18, 0.38, 0.20), "angle_std_deg": 0.17},
}
REPEATABILITY_LOCALIZATIONS = 100

#: Sec. 3.1: the noise of the pose-noise experiment.
NOISE_SIGMA_T_MM = 20.0
NOISE_SIGMA_R_DEG = 20.0
