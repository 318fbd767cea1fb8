"""The thesis's figures, for the report to print beside ours.

``TABLES``: per suite, the title of the thesis's table, the tests its overall figure
averages, and its overall figures. ``THESIS_TESTS``: its per-test figures (chapter 5's
text and bar charts). ``THESIS_NAME``: our agents' counterparts in its tables.
"""

from __future__ import annotations

from deckland.bench.suites import FLOATING

TABLES = {
    "detection": (
        "Table 5.2 — landmark detection, static pad (uniform, mixed, realistic)",
        ("uniform textures", "mosaic", "cluttered scenes"),
        {"DQN-multi": 0.85, "DQN-single": 0.32, "AR-tracker": 0.92, "random": 0.04, "human": 0.88},
    ),
    "floating-detection": (
        "Table 5.3 — landmark detection, floating deck",
        FLOATING,
        {"DQN-marine": 0.88, "DQN-multi": 0.44, "AR-tracker": 0.95, "random": 0.06},
    ),
    "descent": (
        "Table 5.5 — vertical descent, static pad (uniform, mixed, realistic)",
        ("uniform textures", "mosaic", "cluttered scenes"),
        {"DQN-multi": 0.87, "DQN-single": 0.41, "AR-tracker": 0.96, "random": 0.01, "human": 0.91},
    ),
    "floating-descent": (
        "Table 5.6 — vertical descent, floating deck",
        FLOATING,
        {"DQN-marine": 0.81, "DQN-multi": 0.48, "AR-tracker": 0.64, "random": 0.02},
    ),
}
THESIS_TESTS = {
    "detection": {
        "uniform textures": {
            "DQN-multi": 0.91,
            "DQN-single": 0.39,
            "human": 0.90,
            "AR-tracker": 0.95,
            "random": 0.04,
        },
        "altitude 15 m": {"DQN-multi": 0.95},
        "altitude 10 m": {"DQN-multi": 0.93},
        "corrupted marker": {"DQN-multi": 0.81, "AR-tracker": 0.0},
        "mosaic": {"DQN-multi": 0.84, "DQN-single": 0.09, "human": 0.88, "AR-tracker": 0.82},
        "cluttered scenes": {
            "DQN-multi": 0.57,
            "DQN-single": 0.05,
            "human": 0.81,
            "random": 0.03,
            "AR-tracker": 0.84,
        },
    },
    "floating-detection": {
        "usv-static": {"DQN-marine": 0.94, "DQN-multi": 0.41, "AR-tracker": 1.0, "random": 0.06},
        "usv-roll": {"DQN-marine": 0.62, "DQN-multi": 0.42, "AR-tracker": 0.96, "random": 0.06},
        "usv-pitch": {"DQN-marine": 0.98, "DQN-multi": 0.49, "AR-tracker": 0.89, "random": 0.06},
        "usv-roll-pitch": {
            "DQN-marine": 0.98,
            "DQN-multi": 0.43,
            "AR-tracker": 0.94,
            "random": 0.06,
        },
    },
    "descent": {
        "uniform textures": {
            "DQN-multi": 0.89,
            "DQN-single": 0.44,
            "human": 0.91,
            "AR-tracker": 0.98,
        },
        "corrupted marker": {"DQN-multi": 0.51, "AR-tracker": 0.0},
        "mosaic": {
            "DQN-multi": 0.82,
            "DQN-single": 0.40,
            "human": 0.92,
            "random": 0.01,
            "AR-tracker": 0.82,
        },
        "cluttered scenes": {
            "DQN-multi": 0.81,
            "DQN-single": 0.17,
            "human": 0.88,
            "random": 0.01,
            "AR-tracker": 0.91,
        },
    },
    "floating-descent": {
        "usv-static": {"DQN-marine": 0.81, "DQN-multi": 0.51, "AR-tracker": 0.53, "random": 0.0},
        "usv-roll": {"DQN-marine": 0.75, "DQN-multi": 0.45, "AR-tracker": 0.60, "random": 0.0},
        "usv-pitch": {"DQN-marine": 0.80, "DQN-multi": 0.47, "AR-tracker": 0.71, "random": 0.0},
        "usv-roll-pitch": {
            "DQN-marine": 0.79,
            "DQN-multi": 0.49,
            "AR-tracker": 0.75,
            "random": 0.0,
        },
    },
}
THESIS_NAME = {
    "random": "random",
    "ar-tracker": "AR-tracker",
    "human": "human",
    "detection-multi": "DQN-multi",
    "descent-multi": "DQN-multi",
    "detection-marine": "DQN-marine",
    "descent-marine": "DQN-marine",
}
