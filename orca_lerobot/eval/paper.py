"""The paper's published numbers, as data, so that every report sets ours beside theirs.

Copied from the paper's Experiments section (Tables I-III and the reconstruction paragraphs).
Tables I-III are real-hand results (3 trials x 60 s); the reconstruction numbers are the paper's
simulation results over 32 environments.  A metric is ``(mean, std)``; ``std`` is ``None`` where
the paper prints a bare number (e.g. Extero-PPO's DC "0").
"""

from __future__ import annotations

Metric = tuple[float, float | None]
Row = dict[str, Metric]  # rpm, ra, dfsr, dc

METRICS = ("rpm", "ra", "dfsr", "dc")


def row(rpm: Metric, ra: Metric, dfsr: Metric, dc: Metric) -> Row:
    return {"rpm": rpm, "ra": ra, "dfsr": dfsr, "dc": dc}


# Table I: PT vs PPO baselines, real ORCA hand, per cube size (mm).
TABLE_I: dict[int, dict[str, Row]] = {
    55: {
        "Proprio-PPO": row((3.83, 0.51), (92.59, 10.47), (89.74, 14.51), (0.33, 0.58)),
        "Extero-PPO": row((3.08, 0.12), (100.0, 0.0), (100.0, 0.0), (0.0, None)),
        "PT-Motor": row((9.33, 0.63), (96.19, 6.60), (98.10, 3.30), (0.33, 0.58)),
        "PT-Joint": row((11.83, 0.52), (100.0, 0.0), (100.0, 0.0), (0.0, None)),
    },
    65: {
        "Proprio-PPO": row((5.17, 0.12), (86.98, 9.21), (100.0, 0.0), (0.0, None)),
        "Extero-PPO": row((4.83, 0.12), (100.0, 0.0), (100.0, 0.0), (0.0, None)),
        "PT-Motor": row((8.53, 1.48), (100.0, 0.0), (96.34, 5.18), (0.33, 0.58)),
        "PT-Joint": row((11.33, 0.12), (100.0, 0.0), (100.0, 0.0), (0.0, None)),
    },
}

# Table II: observation window T, with joint sensors (PT-Joint) and without (PT-Motor); 55 mm cube.
TABLE_II: dict[str, dict[int, Row]] = {
    "PT-Joint": {
        1: row((8.33, 0.14), (100.0, 0.0), (100.0, 0.0), (0.0, 0.0)),
        3: row((8.17, 1.04), (100.0, 0.0), (100.0, 0.0), (0.0, 0.0)),
        6: row((8.75, 0.25), (100.0, 0.0), (100.0, 0.0), (0.0, 0.0)),
        10: row((11.83, 0.52), (100.0, 0.0), (100.0, 0.0), (0.0, 0.0)),
    },
    "PT-Motor": {
        1: row((7.83, 0.14), (97.0, 5.2), (100.0, 0.0), (0.0, 0.0)),
        3: row((9.25, 1.09), (73.9, 14.3), (78.2, 10.3), (2.0, 1.0)),
        6: row((8.33, 0.14), (71.9, 7.2), (100.0, 0.0), (0.0, 0.0)),
        10: row((9.33, 0.63), (96.19, 6.60), (98.10, 3.30), (0.33, 0.58)),
    },
}
# The "Mean" rows of Table II (over the four windows).
TABLE_II_MEAN: dict[str, dict[str, float]] = {
    "PT-Joint": {"rpm": 9.27, "ra": 100.0, "dfsr": 100.0, "dc": 0.0},
    "PT-Motor": {"rpm": 8.69, "ra": 84.75, "dfsr": 94.08, "dc": 0.58},
}

# Table III: encoder architecture and reconstruction loss, w/o sensor (motor), window 10, 55 mm cube.
TABLE_III: dict[str, Row] = {
    "No Recon": row((4.75, 0.75), (68.9, 39.1), (35.0, 20.9), (5.0, 1.7)),
    "MLP": row((5.08, 0.38), (68.1, 19.7), (61.5, 16.8), (2.0, 1.0)),
    "LSTM": row((7.00, 0.25), (95.4, 8.0), (100.0, 0.0), (0.0, 0.0)),
    "Transformer": row((9.33, 0.63), (96.19, 6.60), (98.10, 3.30), (0.33, 0.58)),
}

# Object-position reconstruction (simulation, 32 envs): RMSE in mm, mean +- std across envs.
RECON_ENVS = 32
RECON_RMSE_MM: dict[str, Metric] = {
    "Transformer": (13.70, 4.62),
    "LSTM": (15.64, 4.46),
    "MLP": (17.87, 4.60),
}
# The only per-axis numbers the paper gives: X axis, Transformer vs MLP (a 33 % reduction).
RECON_AXIS_MM: dict[str, dict[str, float]] = {"x": {"Transformer": 6.82, "MLP": 10.11}}
# Relative RMSE of the Transformer vs each baseline, as printed in the figure caption (%).
RECON_RELATIVE_PCT: dict[str, float] = {"MLP": -23.4, "LSTM": -12.2}
# Paired t-tests with Bonferroni correction: Transformer vs baseline.
RECON_STATS: dict[str, dict[str, float | str]] = {
    "MLP": {"p": "< 0.001", "cohens_d": 1.35},
    "LSTM": {"p": "< 0.001", "cohens_d": 1.12},
}

# Joint-state reconstruction (simulation): mean per-joint RMSE, position (rad) and velocity (rad/s).
JOINT_RMSE: dict[str, dict[str, float]] = {
    "Transformer": {"pos": 0.098, "vel": 0.070},
    "LSTM": {"pos": 0.110, "vel": 0.112},
    "MLP": {"pos": 0.146, "vel": 0.168},
}
# The one per-joint number quoted: thumb abduction position RMSE (rad).
THUMB_ABD_POS_RMSE: dict[str, float] = {"MLP": 0.287, "Transformer": 0.114}

# Protocol of the real-hand tables.
TRIALS = 3
TRIAL_SECONDS = 60.0
