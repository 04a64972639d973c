"""Telling what an edit did from two key arrays (addon/mien/keydiff.py, no bpy): the diffs that
pass over equal runs by byte compares give what a key-by-key comparison gives, on random edits
of sorted channels, on channels out of time order, and at the ends."""
import array
import random

import addon_module

keydiff = addon_module.load("keydiff")


def keys(pairs):
    co = array.array("f")
    for t, v in pairs:
        co.extend((t, v))
    return co


def pairs_of(co):
    return [(co[2 * i], co[2 * i + 1]) for i in range(len(co) // 2)]


def reference_time_diff(exp_co, cur_co):
    """Key by key: the first key at each time counts."""
    et, ct = {}, {}
    for i, (t, _v) in enumerate(pairs_of(exp_co)):
        et.setdefault(t, i)
    for i, (t, _v) in enumerate(pairs_of(cur_co)):
        ct.setdefault(t, i)
    inserted = sorted((t, i) for t, i in ct.items() if t not in et)
    removed = sorted((t, i) for t, i in et.items() if t not in ct)
    moved = [(et[t], ct[t]) for t in sorted(et) if t in ct and exp_co[2 * et[t] + 1] != cur_co[2 * ct[t] + 1]]
    return [i for _t, i in inserted], [i for _t, i in removed], moved


def random_channel(rng, n):
    times = sorted(rng.sample(range(4 * n + 10), n))
    return [(float(t), round(rng.random(), 3)) for t in times]


def random_edit(rng, channel):
    """Keys deleted, inserted at free frames and revalued, few or many, anywhere or at the ends."""
    out = list(channel)
    taken = {t for t, _v in out}
    for _ in range(rng.choice((0, 1, 1, 2, 5, 40))):
        what = rng.random()
        if what < 0.4 and out:
            del out[rng.randrange(len(out)) if rng.random() < 0.8 else rng.choice((0, -1))]
        elif what < 0.8:
            t = float(rng.randrange(-3, 4 * len(channel) + 14))
            if t not in taken:
                taken.add(t)
                out.append((t, round(rng.random(), 3)))
                out.sort()
        elif out:
            j = rng.randrange(len(out))
            out[j] = (out[j][0], round(out[j][1] + 0.25, 3))
    return out


def test_time_diff_matches_key_by_key_comparison_on_random_edits():
    rng = random.Random(7)
    for _ in range(3000):
        before = random_channel(rng, rng.choice((0, 1, 2, 3, 10, 200)))
        after = random_edit(rng, before)
        exp_co, cur_co = keys(before), keys(after)
        assert keydiff.time_diff(exp_co, cur_co) == reference_time_diff(exp_co, cur_co), (before, after)


def test_time_diff_of_keys_out_of_time_order_matches_by_time():
    exp_co = keys([(1, 0.1), (2, 0.2), (3, 0.3), (4, 0.4)])
    for cur in ([(1, 0.1), (3, 0.3), (2, 0.2), (4, 0.4)],      # two keys swapped
                [(1, 0.1), (2, 0.2), (2, 0.9), (3, 0.3)],      # two keys at one time
                [(1, 0.1), (2, 0.2), (3, 0.3), (4, 0.4), (0, 0.5)]):  # a key after the last, earlier
        cur_co = keys(cur)
        assert keydiff.time_diff(exp_co, cur_co) == reference_time_diff(exp_co, cur_co), cur
    # the first of two keys at one time counts: the second is neither inserted nor matched
    assert keydiff.time_diff(exp_co, keys([(1, 0.1), (2, 0.2), (2, 0.9), (3, 0.3), (4, 0.4)])) == ([], [], [])


def test_time_diff_names_deleted_inserted_and_revalued_keys():
    before = keys([(0, 0.0), (10, 0.1), (20, 0.2), (30, 0.3), (40, 0.4)])
    after = keys([(0, 0.0), (15, 0.5), (20, 0.7), (30, 0.3), (40, 0.4), (50, 0.6)])
    assert keydiff.time_diff(before, after) == ([1, 5], [1], [(2, 2)])
    assert keydiff.time_diff(before, before) == ([], [], [])
    assert keydiff.time_diff(keys([]), before) == ([0, 1, 2, 3, 4], [], [])
    assert keydiff.time_diff(before, keys([])) == ([], [0, 1, 2, 3, 4], [])


def test_differing_items_finds_every_changed_item():
    rng = random.Random(11)
    for _ in range(2000):
        n = rng.choice((0, 1, 2, 7, 300))
        a = array.array("f", (rng.random() for _ in range(2 * n)))
        b = array.array("f", a)
        for _ in range(rng.choice((0, 1, 3, 30, 2 * n))):
            if n:
                b[rng.randrange(2 * n)] += 1.0
        for width in (1, 2):
            want = [i for i in range(len(a) // width) if a[i * width:(i + 1) * width] != b[i * width:(i + 1) * width]]
            assert keydiff.differing_items(a, b, width) == want
        assert keydiff.index_moves(a, b) == [i for i in range(n) if a[2 * i:2 * i + 2] != b[2 * i:2 * i + 2]]


def test_differing_items_refuses_arrays_of_different_lengths():
    try:
        keydiff.differing_items(array.array("f", [1.0]), array.array("f", [1.0, 2.0]))
    except ValueError as e:
        assert "length" in str(e)
    else:
        raise AssertionError("arrays of different lengths were compared")


def test_match_move_names_each_key_of_a_drag_also_when_blender_resorted_them():
    rng = random.Random(11)
    resorted = kept = 0
    for _ in range(2000):
        n = rng.randrange(1, 60)
        channel = random_channel(rng, n)
        ids = range(100, 100 + n)
        grabbed = set(rng.sample(range(n), rng.randrange(1, min(n, 6) + 1)))
        dt, dv = rng.choice((0.0, 0.5, -0.5, 3.5, -7.5, 40.5)), 1000.0 + rng.random()
        moved = [((t + dt, v + dv) if j in grabbed else (t, v), ids[j], j in grabbed)
                 for j, (t, v) in enumerate(channel)]
        moved.sort(key=lambda k: k[0][0])  # Blender re-sorts a transformed curve by time
        cur_co = keys([k[0] for k in moved])
        cur_sel = array.array("b", [1 if k[2] else 0 for k in moved])
        got = keydiff.match_move(ids, keys(channel), cur_co, cur_sel)
        assert got is not None
        cur_ids, skipped = got
        expected = [k[1] for k in moved]
        assert list(cur_ids) == expected
        assert sorted(skipped) == sorted(grabbed)
        if expected == list(ids):
            assert cur_ids is ids  # no key changed places: the same sequence, not a copy
            kept += 1
        else:
            resorted += 1
    assert resorted > 200 and kept > 200


def test_match_move_refuses_a_change_of_unselected_keys():
    channel = [(1.0, 0.1), (5.0, 0.2), (9.0, 0.3)]
    cur = keys([(1.0, 0.1), (5.0, 0.25), (9.0, 0.3)])
    assert keydiff.match_move(range(3), keys(channel), cur, array.array("b", [0, 0, 0])) is None
    assert keydiff.match_move(range(3), keys(channel), cur, array.array("b", [0, 1, 0])) == (range(3), [1])
