"""The engine's drags against the linear-programming oracle (oracle.py), on fixed seeds: what the
engine guarantees is asserted; the script prints the same counts for more drags."""
import os

import oracle

DRAGS = int(os.environ.get("MIEN_ORACLE_DRAGS", "1500"))


def common_guarantees(c, ex):
    assert c["drags"] == DRAGS and c["pairs"] > DRAGS // 2
    assert c["accepted_invalid"] == 0, ex["accepted_invalid"][:5]
    assert c["band_unsound"] == 0, ex["band_unsound"][:5]
    # no dead ends: a reachable target is reached, alone or with a second key
    assert c["dead_end"] == 0 and c["inside_clamped"] == 0, (ex["dead_end"][:5], ex["inside_clamped"][:5])
    assert c["pair_dead_end"] == 0
    # refusals name a minimal, non-empty set of requirements with no repair
    assert c["conflicts"] > 0
    assert c["conflict_empty"] == 0
    assert c["conflict_not_a_conflict"] == 0, ex["conflict_not_a_conflict"][:5]
    assert c["conflict_not_minimal"] == 0, ex["conflict_not_minimal"][:5]
    # the band's own edge is reachable
    assert c["edge_refused"] <= 0.005 * c["edge"]
    # the search rarely runs out of budget (and says so when it does: a reason of its own)
    assert c["updates"] > DRAGS and c["refused_search_budget"] <= 0.001 * c["updates"]
    assert c["refused_None"] == 0  # every refusal gives its reason


def test_linear_requirements_have_exact_bands_and_no_dead_ends(engine):
    """Ranges, differences and speeds over fixed times: propagation is exact on these."""
    c, ex = oracle.run(engine, DRAGS, seed=11, kinds=("range", "difference", "speed"))
    print(dict(c))
    common_guarantees(c, ex)
    assert c["band_wider"] == 0, ex["band_wider"][:5]
    assert c["band_narrower"] == 0
    assert c["past"] > 0 and c["past_short"] == 0  # a drag past the band stops at its edge


def test_ratios_are_sound_on_the_grid(engine):
    c, ex = oracle.run(engine, DRAGS, seed=12, kinds=("range", "difference", "speed", "ratio"))
    print(dict(c))
    common_guarantees(c, ex)
    # bands and stops may lie a few grid steps inside a continuous optimum that a ratio binds
    assert c["band_narrower_max_steps"] <= oracle.GRID_SLACK_STEPS
    assert c["past_short"] <= 0.02 * c["past"] and c["past_short_steps"] <= 2 * oracle.GRID_SLACK_STEPS
