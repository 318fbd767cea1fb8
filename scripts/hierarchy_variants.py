"""The marine hierarchy's settings on the validation split's sea landings: each variant's
landings over the tests in calm air and 6 m/s at the chosen sea states, and how many
episodes read a lost marker. Used to choose HIERARCHY_SETTINGS["marine"].

Usage: python scripts/hierarchy_variants.py OUT.json EPISODES VARIANTS STATES [WINDS [FIRST]]
  VARIANTS: comma-separated, each "base" or "+"-joined settings among desc=<set>
  (the descent net: a shipped set's name, or a .safetensors file), sym=<symmetry>, above=<m>,
  lost=<moves>, floor=<m> (the last step down's floor before the touchdown), timed=1
  (the heave-timed touchdown), waits=<steps> (its longest wait for a quiet deck),
  steady=<m/s> (the last step down only when the camera saw the drone drift no faster),
  ring=<ratio> (the touchdown's ring detector also searches pads up to that many times
  the size the altimeter gives), agree=1 (land only when the pad's size agrees with the
  altimeter), det=<model> (the detection net: a shipped name or a model file),
  detsym=<symmetry> (its averaging; default: a shipped model's own, none for a file),
  detmargin=<q> (its trigger only when it beats every move by that much in Q, which above
  12 m also holds back "descend"; default: a shipped model's own, 0 for a file) and
  looks=<k> (the detection's trigger taken only after k + 1 triggers in a row, hovering
  between them), oracle=<descent|detection|both|trigger|centring> (for a diagnosis only:
  that network replaced by the privileged expert, which reads the true pad offset;
  trigger: the expert in the detection phase only; centring: the expert only where a
  centring net centres the descent above above=), centre=<model> (that centring
  flown by another net than the detection's, a shipped name or a file, averaged as
  detsym= says, over the eight views by default: a detection-task net, or a descent-task
  one that ends at the hand-over, e.g. trained with end_height = 12) and
  form=<land|setpoints|ppo|follow> (land: Landing-v0's own; setpoints: on the continuous
  landing, its last descent closed loop, as hierarchy-marine-continuous; ppo: on the
  continuous landing, its last descent handed to the shipped ppo-marine; follow: on the
  continuous landing's 0.5-s steps, its last descent following the deck down, as
  hierarchy-marine-following does with its other settings, closing=0.15,
  centre=centring-marine, above=5, ring=1.4 (sizes up to 1.12**2), crest=0.4,
  relocate=1, calmclosing=0.5, calmspread=0.2, lowmiddle=1, blind=5 and blindholds=5),
  final=<agent> (form=ppo's continuous agent instead of ppo-marine, e.g.
  ppo-marine-guarded), climb=<m> (the continuous forms: an abort climbs until the
  altimeter reads that much, then hovers),
  quiet=<m/s> (form=follow: the close only while the deck is predicted to rise no faster,
  else it keeps standoff=<m>, DeckFollower's by default, over the deck), rise=<s> (form=
  follow: the deck's speed no slower upward than measured over the last that many
  seconds of range readings), closing=<m/s> (form=follow: the follower's closing speed on
  the deck within 0.6 m of it, 0.3 by default; hierarchy-marine-following flies 0.15,
  FOLLOWING_CLOSING_SPEED, and calmclosing=0.5 up to calmspread=0.2),
  calmclosing=<m/s> (form=follow: that closing speed instead over a deck whose heave
  spreads no more than calmspread=<m>, 0.4 by default), crest=<m>
  (form=follow: over a deck whose heave spreads more than that, the close holds the
  highest deck height of the last 20 s, once the readings span 19 s, lowered by
  crestsink=<m/s>, 0.05 by default, while it waits, and rises with a deck that comes up
  faster than the closing speed: it meets the deck near a crest), relocate=1 (crest=: a
  last-descent frame with no fix climbs back to the touchdown height over the deck),
  lowmiddle=1 (form=follow: the hierarchy's check for a drone hovering below 1 m over the
  deck, and floor='s step down, measure over the deck's middle height, from the follower's
  heave timer, where it sees the deck move), blind=<m> (under that height the descent's
  descend steps wait, hovering, for the range finder to echo in ECHO_SHARE of its readings
  of the last ECHO_WINDOW_SECONDS), blindholds=<k> (blind=: after k blind descent steps in a
  row the try aborts, "range finder blind", and the continuous forms climb clear),
  around=<k> (the continuous forms: the first k aborts climb until the altimeter reads
  aroundat=<m>, 12 by default, and start again from detection, or with aroundto=descent
  from the descent; aroundsea=<m>: only where the deck's heave spread no more when the
  abort came), closed=<s> (form=follow: the touchdown's centring flown closed loop on the
  short step, for at most that long), rate=<1/s>
  (form=follow: the share of the fix's offset a lateral set-point covers per second),
  within=<m> (form=follow: the last descent holds its height while the fix is farther off),
  closedsea=<m> (closed= only over a deck whose heave spreads no more), descend=<m>
  (closed=: the descent flown closed loop too from that height down, where the ring detector
  has a fix), reckon=<k> (form=follow: the last descent steers on the last fix carried on by
  the optical flow for up to k frames without a ring), closeup=<m> (reckon=: frames without
  a ring taken that close to the deck or closer are first matched inside the pad's own image
  near the last offset, a fresh measurement), cut=<m> (form=follow: the descent's descend
  step under way, its settle's hovers included, is cut once the altimeter reads that much or
  less, at most the touchdown height, the rest of it keeping that height over the deck),
  dsettle=<s> (form=follow: the hover after each descend step, 2 s by default),
  dsettleabove=<m> (dsettle='s shorter hover only for descend steps begun with the altimeter
  reading more than that), hold=1 (the continuous forms: each heave timer, timed=1's and a
  -timed final's, predicts the touchdown of set-points that descend MOVE_SECONDS of every
  step and hover for the rest, not of a descent to contact); e.g.
  python scripts/hierarchy_variants.py out.json 20 base,sym=rotations+above=12+lost=14 1,3,5
STATES: comma-separated sea states; WINDS (optional, default 0,6): the winds in m/s;
FIRST (optional, default 0): the first episode's place in the validation split's seeds, so
that a confirmation flies seeds that no screen has.
Each variant's misses are counted by how they ended, and each variant after the first is
compared with the first on the same episodes (the paired difference in landings and its
95 % interval).
"""

import json
import math
import sys
import time
from collections import Counter

import gymnasium as gym
import numpy as np

from deckland.agents.expert import expert_actions
from deckland.agents.factory import make_agent
from deckland.agents.heave import DeckFollower, HeaveTimer
from deckland.agents.hierarchy import (
    FOLLOWING_HOLD_SECONDS,
    GO_AROUND_PHASES,
    HierarchicalLandingAgent,
    HierarchySettings,
    SetPointHierarchy,
    landing_ending,
)
from deckland.agents.zoo import load_model
from deckland.bench.suites import SPLITS, sea_landing_tests
from deckland.classic.detector import PadRingDetector
from deckland.envs.base import SensorReadings
from deckland.envs.detection import MOVE_SECONDS
from deckland.envs.tasks import TASKS
from deckland.evaluation import paired_difference_interval, run_episode


class OracleHierarchy(HierarchicalLandingAgent):
    """The hierarchy with sub-agents that may read the true offsets: it keeps the env's
    whole info for them and gives its own logic the sensors alone, as for any agent."""

    privileged = True

    def observe(self, info) -> None:
        self.info = info
        super().observe(SensorReadings(info))


class TaskOracle:
    """The privileged expert of one sub-task, reading the info its hierarchy was given
    (not ``ExpertAgent``, whose reset forgets the info: the hierarchy resets its sub-agents
    at every change of phase)."""

    def __init__(self, task: str) -> None:
        self.task, self.hierarchy = task, None

    def reset(self) -> None:
        pass  # stateless: the info is the hierarchy's, refreshed by its every observe

    def act(self, observation) -> int:
        info = self.hierarchy.info
        return int(expert_actions(self.task, info["offset"][None], [info["uav_yaw"]])[0])


class PhaseSwitch:
    """The detection slot's agent: ``usual``, but ``instead`` in the hierarchy's phase
    ``phase`` (the detection phase: the slot also centres the drone in the descent)."""

    def __init__(self, usual, instead, phase: str) -> None:
        self.usual, self.instead, self.phase = usual, instead, phase
        self.hierarchy = None

    def reset(self) -> None:
        self.usual.reset()
        self.instead.reset()

    def act(self, observation) -> int:
        flier = self.instead if self.hierarchy.phase == self.phase else self.usual
        return int(flier.act(observation))


class HandedOver(SetPointHierarchy):
    """The hierarchy on the continuous landing until it would land; from there the
    continuous policy ``final`` flies, having read the drone's sensors all along."""

    def __init__(self, hierarchy: HierarchicalLandingAgent, final, **settings) -> None:
        self.final_policy = final  # before the base's __init__, whose reset resets it
        super().__init__(hierarchy, **settings)

    def reset(self) -> None:
        super().reset()
        self.final_policy.reset()

    def observe(self, readings) -> None:
        super().observe(readings)
        observe = getattr(self.final_policy, "observe", None)  # an agent may read no sensors
        if observe is not None:
            observe(SensorReadings(readings))

    def final_setpoint(self, observation: np.ndarray) -> np.ndarray:
        return self.final_policy.act(observation)


FORMS = ("land", "setpoints", "ppo", "follow")
ORACLES = ("descent", "detection", "both", "trigger", "centring")


def variant(spec: str):
    default = HierarchySettings()
    chosen = {"desc": "marine", "sym": default.descent_symmetry, "above": None, "lost": "6",
              "floor": None, "timed": "0", "waits": "5", "steady": None,
              "ring": None, "agree": "0", "det": "detection-marine", "detsym": None,
              "detmargin": None, "looks": "0", "oracle": None, "form": "land",
              "centre": None, "final": "ppo-marine", "climb": None,
              "hold": "0", "quiet": None, "standoff": None, "rise": None, "around": "0",
              "aroundat": None, "aroundsea": None, "closed": None, "rate": None,
              "within": None, "closedsea": None, "descend": None,
              "reckon": None, "aroundto": None, "dsettle": None,
              "dsettleabove": None, "closing": None,
              "calmclosing": None, "calmspread": None, "closeup": None, "cut": None, "crest": None,
              "crestsink": None, "relocate": None, "lowmiddle": None, "blind": None,
              "blindholds": None}  # fmt: skip
    for part in spec.split("+"):
        key, _, value = part.partition("=")
        if key in chosen:
            chosen[key] = value
        elif key != "base":
            known = ", ".join(chosen)
            raise SystemExit(f"unknown setting {key!r}; use one of {known}")
    scales = (0.88, 1.0, 1.12)
    if chosen["ring"] is not None:
        steps = math.floor(math.log(float(chosen["ring"])) / math.log(1.12) + 1e-9)
        scales = (0.88, 1.0, *(1.12**k for k in range(1, steps + 1)))
    descent = chosen["desc"]
    margin = None if chosen["detmargin"] is None else float(chosen["detmargin"])
    if not descent.endswith(".safetensors"):
        descent = f"descent-{descent}"
    oracle = chosen["oracle"]
    if oracle not in (None, *ORACLES):
        raise SystemExit(f"oracle={oracle!r}: use one of {', '.join(ORACLES)}")
    if oracle == "centring" and chosen["centre"] is not None:
        raise SystemExit("oracle=centring and centre= fill the same slot: give one of them")
    if (oracle == "centring" or chosen["centre"]) and chosen["above"] is None:
        raise SystemExit("oracle=centring and centre= need above=: without it no net centres")
    if chosen["form"] not in FORMS:
        raise SystemExit(f"form={chosen['form']!r}: use one of {', '.join(FORMS)}")
    if chosen["final"] != "ppo-marine" and chosen["form"] != "ppo":
        raise SystemExit("final= is form=ppo's hand-over; add form=ppo")
    if chosen["quiet"] is not None and chosen["form"] != "follow":
        raise SystemExit("quiet= gates form=follow's close on a quiet deck; add form=follow")
    if chosen["rise"] is not None and chosen["form"] != "follow":
        raise SystemExit("rise= is form=follow's measured deck speed; add form=follow")
    for key in ("closing", "calmclosing", "calmspread", "crest", "crestsink"):
        if chosen[key] is not None and chosen["form"] != "follow":
            raise SystemExit(f"{key}= shapes form=follow's close on the deck; add form=follow")
    if chosen["calmspread"] is not None and chosen["calmclosing"] is None:
        raise SystemExit("calmspread= is where calmclosing='s speed applies; add calmclosing=<m/s>")
    if chosen["crestsink"] is not None and chosen["crest"] is None:
        raise SystemExit("crestsink= is how fast the crest= close's level sinks; add crest=<m>")
    if chosen["standoff"] is not None and chosen["quiet"] is None:
        raise SystemExit("standoff= is where quiet='s gate waits; add quiet=<m/s>")
    gate = {}
    for key, name in (("quiet", "quiet_rise"), ("standoff", "standoff"), ("rise", "rise_window"),
                      ("closing", "closing_speed"),
                      ("calmclosing", "calm_closing_speed"), ("calmspread", "calm_spread"),
                      ("crest", "crest_spread"),
                      ("crestsink", "crest_sink")):  # fmt: skip
        if chosen[key] is not None:
            try:
                gate[name] = float(chosen[key])
            except ValueError:
                raise SystemExit(f"{key}={chosen[key]}: give a number") from None
    if chosen["climb"] is not None and chosen["form"] == "land":
        raise SystemExit("climb= is the continuous forms' abort; add form=setpoints, ppo or follow")
    climb_to = None
    if chosen["climb"] is not None:
        try:
            climb_to = float(chosen["climb"])
        except ValueError:
            climb_to = math.nan
        if not climb_to > 0:
            raise SystemExit(f"climb={chosen['climb']}: give the wave-off's height in m, above 0")
    around = {}
    for key, name, kind in (("around", "go_arounds", int), ("aroundat", "go_around_height", float),
                            ("aroundsea", "go_around_spread", float)):  # fmt: skip
        if chosen[key] is not None and (key != "around" or chosen[key] != "0"):
            try:
                around[name] = kind(chosen[key])
            except ValueError:
                raise SystemExit(f"{key}={chosen[key]}: give a number") from None
    if around and chosen["form"] == "land":
        raise SystemExit("around= is the continuous forms' go-around; add form=setpoints, ppo"
                         " or follow")  # fmt: skip
    if around.get("go_arounds", 1) < 1:
        raise SystemExit(f"around={chosen['around']}: give how many go-arounds, 1 or more")
    if chosen["aroundto"] is not None:
        if chosen["aroundto"] not in GO_AROUND_PHASES:
            raise SystemExit(
                f"aroundto={chosen['aroundto']}: use one of {', '.join(GO_AROUND_PHASES)}"
            )
        around["go_around_phase"] = chosen["aroundto"]
    if around and "go_arounds" not in around:
        raise SystemExit("aroundat=, aroundsea= and aroundto= shape the go-around: add around=<k>")
    if "go_around_spread" in around and chosen["form"] != "follow":
        raise SystemExit("aroundsea= reads form=follow's heave timer; add form=follow")
    closed_loop = {}
    for key, name in (("closed", "centre_seconds"), ("rate", "centring_rate"),
                      ("within", "descent_within"), ("closedsea", "centre_spread"),
                      ("descend", "closed_descent_below"),
                      ("dsettle", "descend_settle_seconds"),
                      ("dsettleabove", "descend_settle_above"),
                      ("closeup", "close_range_below"), ("cut", "descend_floor")):  # fmt: skip
        if chosen[key] is not None:
            if chosen["form"] != "follow":
                raise SystemExit(f"{key}= is form=follow's alone; add form=follow")
            try:
                closed_loop[name] = float(chosen[key])
            except ValueError:
                raise SystemExit(f"{key}={chosen[key]}: give a number") from None
    if chosen["reckon"] is not None:
        if chosen["form"] != "follow":
            raise SystemExit("reckon= steers form=follow's last descent; add form=follow")
        if not chosen["reckon"].isdigit():
            raise SystemExit(f"reckon={chosen['reckon']}: give a whole number of frames")
        closed_loop["reckoned_frames"] = int(chosen["reckon"])
    for key, name in (("closedsea", "centre_spread"), ("descend", "closed_descent_below")):
        if name in closed_loop and "centre_seconds" not in closed_loop:
            raise SystemExit(f"{key}= needs closed='s closed loop: add closed=<s>")
    if chosen["relocate"] is not None:
        if chosen["relocate"] != "1" or chosen["crest"] is None:
            raise SystemExit("relocate=1 climbs back from crest='s close without a fix: give"
                             " relocate=1 with crest=<m>")  # fmt: skip
        closed_loop["relocate_lost"] = True
    if chosen["lowmiddle"] is not None:
        if chosen["lowmiddle"] != "1" or chosen["form"] != "follow":
            raise SystemExit("lowmiddle=1 measures over the follower's deck middle: give"
                             " lowmiddle=1 with form=follow")  # fmt: skip
        closed_loop["low_over_middle"] = True
    if "close_range_below" in closed_loop and "reckoned_frames" not in closed_loop:
        raise SystemExit("closeup= measures reckon='s offset afresh: add reckon=<k>")
    if "descend_settle_above" in closed_loop and "descend_settle_seconds" not in closed_loop:
        raise SystemExit("dsettleabove= keeps dsettle='s shorter hover high up: add dsettle=<s>")
    if chosen["hold"] not in ("0", "1"):
        raise SystemExit(f"hold={chosen['hold']}: use hold=1, or leave it out")
    timed_final = chosen["final"].endswith("-timed")
    timers = chosen["timed"] == "1" or timed_final
    if chosen["form"] == "follow" and chosen["timed"] == "1":
        raise SystemExit("timed=1 waits in the hierarchy's 4-s hovers; form=follow times itself")
    if chosen["hold"] == "1" and (chosen["form"] in ("land", "follow") or not timers):
        raise SystemExit("hold=1 is a heave timer's on the continuous forms: add form=setpoints"
                         " or form=ppo, and timed=1 or a -timed final=")  # fmt: skip
    held = {"hold": MOVE_SECONDS, "period": 2 * MOVE_SECONDS} if chosen["hold"] == "1" else {}
    told = {task: TaskOracle(task) for task in ("detection", "descent") if oracle in (task, "both")}
    detection = told.get("detection")
    if detection is None:
        detection = load_model(chosen["det"], symmetry=chosen["detsym"], final_margin=margin)
    switches, centring = [], None
    if chosen["centre"] is not None:
        centring = load_model(chosen["centre"], symmetry=chosen["detsym"] or "dihedral")
    if oracle == "centring":
        centring = told["detection"] = TaskOracle("detection")
    elif oracle == "trigger":
        told["detection"] = TaskOracle("detection")
        switches.append(detection := PhaseSwitch(detection, told["detection"], "detection"))
    agent = (OracleHierarchy if told else HierarchicalLandingAgent)(
        detection,
        told.get("descent") or load_model(descent, symmetry=chosen["sym"]),
        detection_centres_above=None if chosen["above"] is None else float(chosen["above"]),
        lost_after=int(chosen["lost"]),
        last_step_floor=None if chosen["floor"] is None else float(chosen["floor"]),
        heave=HeaveTimer(**held) if chosen["timed"] == "1" else None,
        max_waits=int(chosen["waits"]),
        steady_drift=None if chosen["steady"] is None else float(chosen["steady"]),
        touchdown=PadRingDetector(scales=scales),
        land_on_agreement=chosen["agree"] == "1",
        trigger_looks=int(chosen["looks"]),
        centring=centring,
        blind_below=None if chosen["blind"] is None else float(chosen["blind"]),
        max_blind_holds=None if chosen["blindholds"] is None else int(chosen["blindholds"]),
    )
    for part in (*told.values(), *switches):
        part.hierarchy = agent
    abort_settings = {"abort_climb_to": climb_to, **around}
    if chosen["form"] == "setpoints":
        agent = SetPointHierarchy(agent, **abort_settings)
    elif chosen["form"] == "follow":
        try:
            agent = SetPointHierarchy(
                agent,
                hold_seconds=FOLLOWING_HOLD_SECONDS,
                follower=DeckFollower(**gate),
                **abort_settings,
                **closed_loop,
            )
        except ValueError as error:
            raise SystemExit(str(error)) from None
    elif chosen["form"] == "ppo":
        final = make_agent(chosen["final"], TASKS["continuous"].env_id)
        if held and timed_final:
            final.heave = HeaveTimer(**held)  # the guard's timer (PadGuard.heave)
        agent = HandedOver(agent, final, **abort_settings)
    if told:
        agent.privileged = True  # a wrapper too: evaluation hands the info to the outermost
    return agent


def main(
    out: str, episodes: int, variants: list[str], states: list[int], winds, first: int = 0
) -> None:
    tests = sea_landing_tests("validation", states, winds)
    results = {}
    for spec in variants:
        agent, start = variant(spec), time.time()
        continuous = isinstance(agent, SetPointHierarchy)
        landed = lost = off_pad = too_hard = arounds = 0
        per_test, each, endings, misses = {}, [], [], Counter()
        for test in tests:
            flown = test.flown_by(("continuous",) if continuous else ("landing",))
            flown = flown.with_control(agent)
            env = gym.make(flown.env_id, **flown.kwargs)
            per_test[test.name] = 0
            for k in range(episodes):
                record = run_episode(agent, env, SPLITS["validation"] + first + k)
                landed += record["success"]
                each.append(int(record["success"]))  # test and seed order: paired comparisons
                per_test[test.name] += record["success"]
                lost += any(why == "marker lost" for _, why in agent.events)
                arounds += getattr(agent, "go_arounds_flown", 0)
                if "impact_speed" in record:
                    off_pad += not record["touchdown_on_pad"]
                    too_hard += record["impact_speed"] > 1.0
                endings.append(landing_ending(record, agent))
                if not record["success"]:
                    misses[endings[-1]] += 1
        n = episodes * len(tests)
        results[spec] = {"landed": landed / n, "lost_marker": lost / n, "episodes": n,
                         "off_pad": off_pad, "too_hard": too_hard, "go_arounds": arounds,
                         "landed_per_test": per_test, "landed_each": each,
                         "ending_each": endings,
                         "misses": dict(misses.most_common())}  # fmt: skip
        print(f"{spec}: landed {landed}/{n} = {landed / n:.3f}, a lost marker in {lost},"
              f" off the pad {off_pad}, too hard {too_hard}, go-arounds {arounds}"
              f" ({time.time() - start:.0f} s)",
              flush=True)  # fmt: skip
        print("  misses:", ", ".join(f"{why} {k}" for why, k in misses.most_common()) or "none")
    with open(out, "w") as file:
        json.dump(results, file, indent=1)
    first, *others = variants
    for spec in others if len(tests) * episodes > 1 else ():
        mean, low, high = paired_difference_interval(
            results[first]["landed_each"], results[spec]["landed_each"]
        )
        print(f"{spec} against {first}: {mean:+.3f} landings per episode,"
              f" 95 % interval [{low:+.3f}, {high:+.3f}] (paired)")  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) not in (5, 6, 7):
        sys.exit(__doc__)
    states = [int(s) for s in sys.argv[4].split(",")]
    winds = [float(w) for w in (sys.argv[5] if len(sys.argv) >= 6 else "0,6").split(",")]
    first = int(sys.argv[6]) if len(sys.argv) == 7 else 0
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3].split(","), states, winds, first)
