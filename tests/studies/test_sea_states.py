"""The sea-state study: the deck moves more as the sea rises, and the table flags what is
over the STANAG 4154 limits."""

from deckland.studies.sea_states import STANAG_4154_LIMITS, deck_motion, sea_state_table


def test_the_deck_moves_more_as_the_sea_rises_and_calm_water_holds_it_still():
    calm, moderate, rough = (deck_motion(s, episodes=4, seconds=200.0) for s in (0, 3, 5))
    assert max(calm["heave"], calm["roll_deg"], calm["pitch_deg"]) < 1e-9
    for key in ("heave", "heave_velocity", "roll_deg", "pitch_deg"):
        assert rough[key] > moderate[key] > 0.0
    # A small hull follows waves far longer than itself: its RMS heave is about Hs / 4.
    assert 0.7 * 0.88 / 4 < moderate["heave"] < 1.3 * 0.88 / 4


def test_the_table_marks_figures_over_the_limits():
    row = {"sea_state": 9, "hs": 1.0, "tp": 5.0, "heave": 0.2, "heave_velocity": 0.5}
    row |= {"roll_deg": STANAG_4154_LIMITS["roll_deg"] + 1, "pitch_deg": 0.1}
    table = sea_state_table([row])
    line = next(line for line in table.splitlines() if line.startswith("| 9 "))
    assert line.count("(over)") == 1 and "3.50 (over)" in line
