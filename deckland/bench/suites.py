"""The benchmark's protocol: its suites, their tests, the splits and their seeds (SPEC §7).

Episode k of a test is ``reset(seed=seed + k)`` for every agent, so all agents meet the
same start poses and textures. The ``test`` split (seeds from :data:`SEED`, the test
textures) is for reporting; the ``validation`` split has the same structure on the
validation textures (:data:`VALIDATION_TEXTURES`) with seeds of its own
(:data:`VALIDATION_SEED`), and every choice (thresholds, switches, models to ship) is
made there, never on test figures. The
protocol is frozen: :func:`protocol_hash` fingerprints every test's parameters and seeds,
and each result carries it.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace

from deckland.envs.tasks import TASKS, task_of_env
from deckland.sim.texture_sets import texture_names

DETECTION = TASKS["detection"].env_id
DESCENT = TASKS["descent"].env_id
LANDING = TASKS["landing"].env_id
FLOATING = ("usv-static", "usv-roll", "usv-pitch", "usv-roll-pitch")
SEED = 20_000
"""Base seed of the test split (episode k: seed SEED + k); training never uses it."""
VALIDATION_SEED = 50_000
"""Base seed of the validation split: apart from the test split's and from the seeds of
training's own periodic evaluation."""
SPLITS = {"test": SEED, "validation": VALIDATION_SEED}
PROTOCOL_VERSION = 7
"""1: the thesis's suites; 2: with the sea suites, the splits and the hash; 3: the sea
suites in wind, with drag and ground effect in every sea test; 4: the camera tier in every
sea test, the velocity loop's integral term that comes with the aerodynamic model, and
each test's episode count (50 per sea test); 5: the range finder's readings at 10 Hz in the
sensor history of every sea test; 6: the bottom camera on a gimbal in every sea test; 7: a
landing test's touchdown is judged on the pad where it came down, not where the drone
rests when its step ends."""
SEA_STATES = tuple(range(6))
"""The sea suites' sea states (``usv-sea-state-N``, calm to rough)."""
EPISODES = 100
"""Episodes per test of the thesis's suites (as the thesis ran them)."""
SEA_EPISODES = 50
"""Episodes per test of the sea suites: 54 tests, so that the whole sea group runs in
minutes; ``--episodes`` overrides it for tighter intervals."""
SEA_RANGE_HZ = 10.0
"""The sea tests' range-finder rate in the sensor history (``range_hz``)."""
SEA_WINDS = (0.0, 6.0, 10.0)
"""The sea suites' mean winds, m/s (calm, 6 and 10), each with Dryden turbulence and
gusts (``deckland.sim.wind``)."""


CONTROL_FORMS = {"landing": ("continuous",)}
"""The other controls a task's tests may be flown with. A landing test is flown with
Landing-v0's macro-actions, or with LandingContinuous-v0's velocity set-points by an agent
that plays those: the same starts, frames, sensors, touchdown rule and flight-time limit,
as the thesis's pilots flew its tests by keypad or by joystick, on the step the agent
declares (``Test.with_control``). The cases, and so the protocol's hash, are the same for
all."""


@dataclass(frozen=True)
class Test:
    """One test of a suite: an env and the arguments that make its cases."""

    name: str
    env_id: str
    kwargs: dict = field(default_factory=dict)
    episodes: int = EPISODES
    """Episodes k = 0 … episodes − 1, each from seed split seed + k."""

    @property
    def task(self) -> str:
        return task_of_env(self.env_id).name

    def flown_by(self, tasks: tuple[str, ...]) -> Test | None:
        """This test as an agent that plays ``tasks`` flies it: on its own env, on the env
        of another control form of its task (:data:`CONTROL_FORMS`), or None."""
        if self.task in tasks:
            return self
        for form in CONTROL_FORMS.get(self.task, ()):
            if form in tasks:
                return replace(self, env_id=TASKS[form].env_id)
        return None

    def with_control(self, agent) -> Test:
        """This test on the continuous landing's step that ``agent`` flies (its ``control``:
        ``hold_seconds`` and ``settle_seconds``); other tests, and agents that declare no
        step, as they are. The cases are the same: a control loop's rate is the pilot's."""
        from deckland.envs.base import agent_control

        control = agent_control(agent, self.env_id)
        return replace(self, kwargs={**self.kwargs, **control}) if control else self


def _floating(env_id: str) -> list[Test]:
    return [Test(p, env_id, {"textures": "water-test", "platform": p}) for p in FLOATING]


def _sea_test(env_id: str, state: int, wind: float) -> Test:
    # Drag and ground effect in calm air too, so that the wind levels differ by the wind;
    # the real camera's frames in every sea test.
    name = f"sea state {state}" + ("" if wind == 0 else f", wind {wind:g} m/s")
    kwargs = {"textures": "water-test", "platform": f"usv-sea-state-{state}"}
    kwargs = {**kwargs, "wind": wind, "aerodynamics": True, "camera_tier": "real"}
    # The range finder's readings within each step, so an agent can time its touchdown.
    kwargs["range_hz"] = SEA_RANGE_HZ
    # Holding its place in the wind tilts the drone up to its tilt cap; a gimbal keeps the
    # camera looking straight down, as on the drones that land at sea.
    kwargs["gimbal"] = True
    return Test(name, env_id, kwargs, SEA_EPISODES)


VALIDATION_TEXTURES = {"test": "train", "water-test": "water-validation"}
"""Each test texture set's validation counterpart: the land's training textures, and for
water the held-out waters no training set draws (a marine network trained on wide sea
grounds has seen every training water); tests on sets without one (the mosaic and
cluttered scenes) have no validation test."""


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
    **{
        f"sea-{task}": [
            _sea_test(env_id, state, wind) for wind in SEA_WINDS for state in SEA_STATES
        ]
        for task, env_id in (("detection", DETECTION), ("descent", DESCENT), ("landing", LANDING))
    },
}
GROUPS = {
    "thesis": ("detection", "descent", "floating-detection", "floating-descent", "landing"),
    "sea": ("sea-detection", "sea-descent", "sea-landing"),
    "all": tuple(SUITES),
}
"""Names for several suites at once: the thesis's (as it reports them), the sea's, all."""
SUITE_NAMES = (*SUITES, *GROUPS)


def resolve_suites(names: list[str]) -> list[str]:
    """Suite names, with each group replaced by its suites (in order, once each)."""
    unknown = [s for s in names if s not in SUITE_NAMES]
    if unknown:
        raise ValueError(f"unknown suite {unknown[0]!r}; valid: {', '.join(SUITE_NAMES)}")
    expanded = [suite for name in names for suite in GROUPS.get(name, (name,))]
    return list(dict.fromkeys(expanded))


def split_suites(split: str = "test") -> dict[str, list[Test]]:
    """The suites of ``split``: ``test`` as they are; ``validation`` with each test's
    textures replaced by their training set (tests without one are left out)."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; valid: {', '.join(SPLITS)}")
    if split == "test":
        return SUITES
    suites = {}
    for name, tests in SUITES.items():
        moved = [
            replace(t, kwargs={**t.kwargs, "textures": VALIDATION_TEXTURES[t.kwargs["textures"]]})
            for t in tests
            if t.kwargs.get("textures") in VALIDATION_TEXTURES
        ]
        if moved:
            suites[name] = moved
    return suites


def sea_landing_tests(split: str = "test", states=None, winds=None) -> list[Test]:
    """The sea landing tests of ``split`` at the chosen sea states and winds (m/s; None:
    all), in the suite's order."""
    return [
        t
        for t in split_suites(split)["sea-landing"]
        if (winds is None or t.kwargs["wind"] in winds)
        and (states is None or int(t.kwargs["platform"].rsplit("-", 1)[1]) in states)
    ]


def protocol(split: str = "test") -> dict:
    """The frozen protocol of ``split``: its version, base seed, and every test's env,
    arguments and the texture names they resolve to, as plain data. The simulator's and
    the agents' own code are not in it: a change there changes figures under the same
    hash, and goes in the changelog."""
    return {
        "version": PROTOCOL_VERSION,
        "split": split,
        "seed": SPLITS[split],
        "suites": {
            name: [
                {
                    "test": t.name,
                    "env": t.env_id,
                    "kwargs": t.kwargs,
                    "episodes": t.episodes,
                    "textures": texture_names(t.kwargs.get("textures", "train")),
                }
                for t in tests
            ]
            for name, tests in split_suites(split).items()
        },
    }


def protocol_hash(split: str = "test") -> str:
    """A fingerprint of :func:`protocol`: any change to a test's parameters or seeds
    changes it (the first 12 hex digits of its SHA-256)."""
    text = json.dumps(protocol(split), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]
