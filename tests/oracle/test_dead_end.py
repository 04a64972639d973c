"""A drag whose repair needs free times far from where they are: one duration-ratio
requirement, 8 keys on 3 channels, nothing blocked, the mouthSmileRight key at frame 55 dragged
to frame 20. Moving mouthSmileLeft's keys to -16 and -15 and mouthSmileRight's to 16, 18, 19 and
20 is a repair (the ratio binds the dragged key, the second mouthSmileLeft key and the jawOpen
keys), so the drag must not be refused. With the key times held, no repair exists: the search
has to free them."""
import time

import pytest

LEFT = [(0.0, 0.7158), (20.0, 0.6344)]
RIGHT = [(34.0, 0.6592), (38.0, 0.704), (53.0, 0.5964), (55.0, 0.214)]
JAW = [(51.0, 0.486), (60.0, 0.056)]
# (mouthSmileLeft@20 - mouthSmileRight@55) / (jawOpen@60 - jawOpen@51) as made: -35 / 9
RATIO = (-35.0 / 9.0, -35.0 / 9.0 + 0.1)


def build(engine):
    m = engine.Model()  # the default grids and time domain (frames -1e6 .. 1e6)
    cps = {}
    for name, keys in (("mouthSmileLeft", LEFT), ("mouthSmileRight", RIGHT), ("jawOpen", JAW)):
        ch = cps[name] = m.channel_add(name, 0.0, 1.0, 0.0)
        ids = m.channel_set_cps(ch, [t for t, _v in keys], [v for _t, v in keys])
        cps.update({(name, t): cp for (t, _v), cp in zip(keys, ids)})
    ratio_keys = [cps["mouthSmileRight", 55.0], cps["mouthSmileLeft", 20.0], cps["jawOpen", 51.0], cps["jawOpen", 60.0]]
    m.local_add("duration", engine.LOCAL_DURATION_RATIO, ratio_keys, *RATIO,
                flags=engine.BLOCK_KEEP_TIMING | engine.BLOCK_KEEP_VALUES, window=0.0)
    return m, cps


@pytest.fixture
def model(engine):
    m, cps = build(engine)
    yield m, cps
    m.close()


def test_the_reported_repair_meets_the_requirement(model):
    m, cps = model
    for name, keys, times in (("mouthSmileLeft", LEFT, [-16.0, -15.0]),
                              ("mouthSmileRight", RIGHT, [16.0, 18.0, 19.0, 20.0])):
        m.channel_set_cps(cps[name], times, [v for _t, v in keys])
    assert m.check()["violations"] == []


def test_the_drag_is_repaired(model):
    m, cps = model
    grabbed = cps["mouthSmileRight", 55.0]
    started = time.process_time()
    edit = m.drag_begin([grabbed], 0, 24.0)  # nothing blocked
    try:
        edit.update([20.0], [0.214], 0)
        # A millisecond here; seconds when propagation shaved the free times a frame a round
        # over the whole time domain. CPU time, so a busy machine does not fail it.
        assert time.process_time() - started < 0.5
        changes = edit.changes()
        assert changes[grabbed] == (20.0, 0.214)
        edit.commit()
    finally:
        edit.cancel()
    assert m.check()["violations"] == []


def test_with_the_times_held_there_is_no_repair(engine, model):
    m, cps = model
    edit = m.drag_begin([cps["mouthSmileRight", 55.0]], engine.BLOCK_KEEP_TIMING, 24.0)
    try:
        time_min, _tmax, _vmin, _vmax = edit.feasible()[0]
        assert time_min > 53.0  # the key before it stays at 53
    finally:
        edit.cancel()


def test_posed_as_a_pin_it_is_solved(engine, model):
    """The same problem posed instead of dragged: a local time range pins the grabbed key at
    frame 20, nothing blocked. Adding the pin repairs the take (or refuses it: here it must
    not), and a whole-take solve afterwards finds nothing left to change and does not give up."""
    m, cps = model
    grabbed = cps["mouthSmileRight", 55.0]
    started = time.process_time()
    m.local_add("pin", engine.LOCAL_TIME_RANGE, [grabbed], 20.0, 20.0, flags=0, window=0.0)
    assert time.process_time() - started < 0.5
    assert m.cp_get(grabbed)[0] == 20.0
    assert m.check()["violations"] == []
    edit = m.solve()
    try:
        assert edit.changes() == {}
    finally:
        edit.cancel()
