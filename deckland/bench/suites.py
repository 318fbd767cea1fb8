"""The benchmark's suites: which tests each holds, and the protocol's seeds (SPEC §7).

Episode k of a test is ``reset(seed=SEED + k)`` for every agent, so all agents meet the
same start poses and textures; training and validation never use these seeds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from deckland.envs.tasks import TASKS, task_of_env

DETECTION = TASKS["detection"].env_id
DESCENT = TASKS["descent"].env_id
LANDING = TASKS["landing"].env_id
FLOATING = ("usv-static", "usv-roll", "usv-pitch", "usv-roll-pitch")
SEED = 20_000
"""Base seed of the protocol (episode k: seed SEED + k); training never uses it."""


@dataclass(frozen=True)
class Test:
    """One test of a suite: an env and the arguments that make its cases."""

    name: str
    env_id: str
    kwargs: dict = field(default_factory=dict)

    @property
    def task(self) -> str:
        return task_of_env(self.env_id).name


def _floating(env_id: str) -> list[Test]:
    return [Test(p, env_id, {"textures": "water-test", "platform": p}) for p in FLOATING]


SUITES: dict[str, list[Test]] = {
    "detection": [
        Test("uniform textures", DETECTION, {"textures": "test"}),
        Test("altitude 15 m", DETECTION, {"textures": "test", "altitude": 15.0}),
        Test("altitude 10 m", DETECTION, {"textures": "test", "altitude": 10.0}),
        Test("corrupted marker", DETECTION, {"textures": "test", "marker": "mbzirc-corrupted"}),
        Test("mosaic", DETECTION, {"textures": "mosaic"}),
        Test("cluttered scenes", DETECTION, {"textures": "cluttered"}),
    ],
    "descent": [
        Test("uniform textures", DESCENT, {"textures": "test"}),
        Test("corrupted marker", DESCENT, {"textures": "test", "marker": "mbzirc-corrupted"}),
        Test("mosaic", DESCENT, {"textures": "mosaic"}),
        Test("cluttered scenes", DESCENT, {"textures": "cluttered"}),
    ],
    "floating-detection": _floating(DETECTION),
    "floating-descent": _floating(DESCENT),
    "landing": [
        Test("static pad", LANDING, {"textures": "test"}),
        Test("usv-roll-pitch", LANDING, {"textures": "water-test", "platform": "usv-roll-pitch"}),
    ],
}
SUITE_NAMES = (*SUITES, "all")
