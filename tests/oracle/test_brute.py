"""The engine's drags against the brute-force oracle (brute.py), on fixed seeds: every
requirement kind, time and value drags, one and two keys, every blocking policy. What the
engine guarantees is asserted; the script prints the same counts for more drags."""
import os

import brute

DRAGS = int(os.environ.get("MIEN_BRUTE_DRAGS", "300"))


def test_every_kind_and_policy_against_the_enumeration(engine):
    d = brute.run(engine, DRAGS, seed=21)
    c, ex = d.counts, d.examples
    print(dict(c))
    assert c["drags"] == DRAGS and c["pairs"] > DRAGS // 2
    # every kind, every policy, drags in time and in value
    assert all(c["kind_" + k] > 0 for k in brute.KINDS), [k for k in brute.KINDS if not c["kind_" + k]]
    assert all(c["policy_" + p] > 0 for p in brute.policies(engine)), dict(c)
    assert c["drags_in_time"] > DRAGS // 4 and c["drags_in_value"] > DRAGS // 4
    assert c["oracle_too_big"] <= 0.02 * c["drags"]  # the enumeration answered nearly all
    assert c["accepted_invalid"] == 0, ex["accepted_invalid"][:5]
    assert c["oracle_missed"] == 0, ex["oracle_missed"][:5]
    assert c["band_unsound"] == 0, ex["band_unsound"][:5]
    assert c["band_wider_linear"] == 0, ex["band_wider_linear"][:5]
    assert c["dead_end"] == 0, ex["dead_end"][:5]
    assert c["edge_dead_end"] == 0, ex["edge_dead_end"][:5]
    assert c["conflicts"] > 0 and c["conflict_empty"] == 0, ex["conflict_empty"][:5]
    assert c["conflict_not_a_conflict"] == 0 and c["conflict_not_minimal"] == 0, (
        ex["conflict_not_a_conflict"][:5], ex["conflict_not_minimal"][:5])
    assert c["past"] > 0 and c["past_short"] == 0, ex["past_short"][:5]
    # the search rarely runs out of budget (and says so when it does: a reason of its own)
    assert c["updates"] > DRAGS and c["refused_search_budget"] <= 0.001 * c["updates"]
    assert c["refused_None"] == 0  # every refusal gives its reason
    # a refusal on the band's edge: for nonlinear kinds where the band is wider than exact
    assert c["edge_refused_band_wider"] <= 0.005 * c["edges"], ex["edge_refused_band_wider"][:5]
