"""The CP-to-channel map of a session (addon/mien/cp_map.py, no bpy): a channel loaded whole is
one range of ids, a channel edited key by key is held id by id, and both read as a dict."""

import addon_module

cp_map = addon_module.load("cp_map")


def as_dict(m):
    return dict(m.items())


def test_ranges_and_single_ids_read_as_one_dict():
    m = cp_map.CpChannels()
    m.set_channel(0, [10, 11, 12])
    m.set_channel(1, [13, 14])
    m.set_channel(2, [30, 17, 21])  # out of order: held id by id
    assert m.held_one_by_one() == 3
    want = {10: 0, 11: 0, 12: 0, 13: 1, 14: 1, 30: 2, 17: 2, 21: 2}
    assert as_dict(m) == want
    assert all(m[cp] == i and cp in m and m.get(cp) == i for cp, i in want.items())
    for cp in (9, 15, 16, 22, 31):
        assert cp not in m and m.get(cp, -1) == -1
    try:
        m[15]
    except KeyError:
        pass
    else:
        raise AssertionError("a CP of no channel was found")


def test_a_channel_given_new_ids_forgets_its_old_ones():
    m = cp_map.CpChannels()
    m.set_channel(0, [0, 1, 2, 3])
    m.set_channel(1, [4, 5])
    m.set_channel(0, [0, 2, 3, 6])  # one key removed, one inserted
    assert as_dict(m) == {0: 0, 2: 0, 3: 0, 6: 0, 4: 1, 5: 1}
    m.set_channel(0, [7, 8])  # loaded again whole
    assert as_dict(m) == {7: 0, 8: 0, 4: 1, 5: 1} and m.held_one_by_one() == 0
    m.drop_channel(1)
    m.set_channel(2, [])
    assert as_dict(m) == {7: 0, 8: 0}


def test_a_range_given_by_its_ends_reads_as_its_ids():
    m = cp_map.CpChannels()
    m.set_channel(0, [3, 9])
    m.set_range(1, 10, 4)
    m.set_range(0, 20, 2)  # replaces the ids held one by one
    m.set_range(2, 0, 0)  # no key
    assert as_dict(m) == {10: 1, 11: 1, 12: 1, 13: 1, 20: 0, 21: 0}
    assert m.held_one_by_one() == 0 and 14 not in m and 9 not in m
    m.set_channel(1, [10, 12])  # a key removed: held id by id
    assert as_dict(m) == {10: 1, 12: 1, 20: 0, 21: 0} and 11 not in m
