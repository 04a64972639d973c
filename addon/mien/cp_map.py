# SPDX-License-Identifier: GPL-3.0-or-later
"""Which channel each CP of a session is on.

A channel loaded whole (mien_channel_set_cps) gets consecutive CP ids, so it is held as one
range; a channel whose CPs were inserted and removed one by one is held id by id. Loading a
long take thus costs one entry per channel rather than one per key. Reads are those of a
dict (``m[cp]``, ``m.get(cp)``, ``cp in m``, ``m.items()``); writes give a channel all its CPs
at once (``set_channel``)."""

import bisect
import collections
import itertools


class CpChannels:
    def __init__(self):
        self._starts = []   # first id of each range, sorted
        self._ranges = []   # (first id, count, channel) in the order of _starts
        self._single = {}   # cp -> channel, for channels not held as a range
        self._held = {}     # channel -> ("range", first, count) or ("single", ids)

    def set_channel(self, i, ids):
        """Channel i holds exactly the CPs `ids` (in time order) from now on."""
        n = len(ids)
        if isinstance(ids, range) and ids.step == 1:
            self.set_range(i, ids.start, n)
            return
        if n and ids[-1] - ids[0] == n - 1 and ids == list(range(ids[0], ids[0] + n)):
            self.set_range(i, ids[0], n)
            return
        self.drop_channel(i)
        if n:
            ids = list(ids)
            self._single.update(dict.fromkeys(ids, i))
            self._held[i] = ("single", ids)

    def set_range(self, i, first, n):
        """Channel i holds exactly the CPs first, first + 1, ..., first + n - 1 from now on."""
        self.drop_channel(i)
        if n:
            k = bisect.bisect_left(self._starts, first)
            self._starts.insert(k, first)
            self._ranges.insert(k, (first, n, i))
            self._held[i] = ("range", first, n)

    def drop_channel(self, i):
        held = self._held.pop(i, None)
        if held is None:
            return
        if held[0] == "range":
            k = bisect.bisect_left(self._starts, held[1])
            del self._starts[k]
            del self._ranges[k]
        else:  # a CP is on one channel only: its entry is this channel's (popped at C speed)
            collections.deque(map(self._single.pop, held[1], itertools.repeat(None)), maxlen=0)

    def get(self, cp, default=None):
        i = self._single.get(cp)
        if i is not None:
            return i
        k = bisect.bisect_right(self._starts, cp) - 1
        if k >= 0:
            first, n, i = self._ranges[k]
            if cp < first + n:
                return i
        return default

    def __getitem__(self, cp):
        i = self.get(cp)
        if i is None:
            raise KeyError(cp)
        return i

    def __contains__(self, cp):
        return self.get(cp) is not None

    def held_one_by_one(self):
        """How many CPs are held id by id (the others by ranges)."""
        return len(self._single)

    def items(self):
        for first, n, i in self._ranges:
            for cp in range(first, first + n):
                yield cp, i
        yield from self._single.items()
