# SPDX-License-Identifier: GPL-3.0-or-later
"""One channel of a session: its keys as Blender holds them (Snap) and what the session knows of
it (Channel: the engine channel, the F-curve, the good state and what Blender shows now)."""

import array

from . import curves, persistence


class Snap:
    """One channel's keys as Blender holds them, with the CP id of each array slot. `ids` is
    never changed in place: a new order gets a new list, so copies share it and "same order"
    is an identity test instead of a comparison of the whole channel; copies share the index
    of `ids` too (built on first use, by whichever copy needs it). `sel` is None where the
    selection was not read (a build does not read it, 18 ms at 52 x 7652 keys): writing such
    a state back leaves each key's selection as Blender shows it."""

    __slots__ = ("ids", "co", "hl", "hr", "sel", "_index", "_digest")

    def __init__(self, ids, co, hl, hr, sel):
        self.ids = ids
        self.co = co
        self.hl = hl
        self.hr = hr
        self.sel = sel
        self._index = [None]  # {cp: slot} of ids, shared with the copies that share ids
        self._digest = None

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
        """{cp: array slot}."""
        cell = self._index
        if cell[0] is None:
            cell[0] = {cp: i for i, cp in enumerate(self.ids)}
        return cell[0]

    def renumber(self, ids):
        self.ids = list(ids)
        self._index = [None]

    def copy(self):
        c = Snap(self.ids, array.array("f", self.co), array.array("f", self.hl),
                 array.array("f", self.hr), None if self.sel is None else array.array("b", self.sel))
        c._index = self._index
        c._digest = self._digest
        return c

    def pos(self, cp):
        i = self.index[cp]
        return self.co[2 * i], self.co[2 * i + 1]


def read_snap(fc, ids, with_selection=True):
    co, sel, hl, hr = curves.read_fcurve(fc, with_selection=with_selection)
    return Snap(list(ids), co, hl, hr, sel)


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
