# SPDX-License-Identifier: GPL-3.0-or-later
"""One channel of a session: its keys as Blender holds them (Snap) and what the session knows of
it (Channel: the engine channel, the F-curve, the good state and what Blender shows now)."""

import array

from . import curves, persistence


class RangeIndex:
    """{cp: slot} of consecutive ids first, first + 1, ...: computed, not stored."""

    __slots__ = ("first", "n")

    def __init__(self, first, n):
        self.first = first
        self.n = n

    def get(self, cp, default=None):
        slot = cp - self.first
        return slot if 0 <= slot < self.n else default

    def __getitem__(self, cp):
        slot = self.get(cp)
        if slot is None:
            raise KeyError(cp)
        return slot

    def __contains__(self, cp):
        return 0 <= cp - self.first < self.n


class Snap:
    """One channel's keys as Blender holds them, with the CP id of each array slot. `ids` is
    never changed in place: a new order gets a new sequence, so copies share it and "same
    order" is an identity test instead of a comparison of the whole channel (keydiff.same_ids
    where it is not); a channel loaded whole has consecutive ids, held as a range (a list of
    52 x 7652 ids is 20 ms to make). Copies share the index of `ids` too (built on first use,
    by whichever copy needs it), and the key arrays until one of them writes its own in place
    (own_arrays). `sel` is None where the selection was not read (a build does not read it, 18
    ms at 52 x 7652 keys): writing such a state back leaves each key's selection as Blender
    shows it."""

    __slots__ = ("ids", "co", "hl", "hr", "sel", "_index", "_digest", "_shared")

    def __init__(self, ids, co, hl, hr, sel):
        self.ids = ids
        self.co = co
        self.hl = hl
        self.hr = hr
        self.sel = sel
        self._index = [None]  # {cp: slot} of ids, shared with the copies that share ids
        self._digest = None
        self._shared = False  # the key arrays are another snap's too

    def digest(self):
        """persistence.co_digest(co), kept until co is written (the writers below reset it)."""
        if self._digest is None:
            self._digest = persistence.co_digest(self.co)
        return self._digest

    @property
    def n(self):
        return len(self.ids)

    @property
    def index(self):
        """{cp: array slot} (get, [] and in)."""
        cell = self._index
        if cell[0] is None:
            ids = self.ids
            if isinstance(ids, range) and ids.step == 1:
                cell[0] = RangeIndex(ids.start, len(ids))
            else:
                cell[0] = {cp: i for i, cp in enumerate(ids)}
        return cell[0]

    def renumber(self, ids):
        self.ids = ids if isinstance(ids, range) else list(ids)
        self._index = [None]

    def copy(self):
        """The same state; both share the key arrays until one writes in place (own_arrays)."""
        c = Snap(self.ids, self.co, self.hl, self.hr, self.sel)
        c._index = self._index
        c._digest = self._digest
        c._shared = self._shared = True
        return c

    def own_arrays(self):
        """Makes the key arrays this snap's own (copies them if another snap shares them): to be
        called before writing them in place."""
        if self._shared:
            self.co, self.hl, self.hr = (array.array("f", a) for a in (self.co, self.hl, self.hr))
            if self.sel is not None:
                self.sel = array.array("b", self.sel)
            self._shared = False

    def pos(self, cp):
        i = self.index[cp]
        return self.co[2 * i], self.co[2 * i + 1]


def read_snap(fc, ids, with_selection=True):
    co, sel, hl, hr = curves.read_fcurve(fc, with_selection=with_selection)
    return Snap(ids if isinstance(ids, range) else list(ids), co, hl, hr, sel)


class Channel:
    __slots__ = ("name", "path", "cid", "vmin", "vmax", "fcurve", "good", "shown", "error", "diff")

    def __init__(self, name, vmin, vmax):
        self.name = name
        self.path = curves.data_path(name)
        self.cid = -1
        self.vmin = vmin
        self.vmax = vmax
        self.fcurve = None
        self.good = None   # Snap matching the model's committed state (None: no F-curve)
        self.shown = None  # Snap of what Blender shows now (differs during a pending edit)
        self.error = ""
        self.diff = set()  # CPs shown away from their good position

    def show_good(self, snap):
        """`snap` is the good state and Blender shows it."""
        self.good = snap
        self.shown = snap.copy() if snap is not None else None
        self.diff = set()
