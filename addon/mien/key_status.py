# SPDX-License-Identifier: GPL-3.0-or-later
"""What the overlay's key markers mean (paper 3.6: set, free, blocking and frozen keys shown in
different colours), without bpy, so that the rules are testable anywhere.

A key has two variables, its time and its value, and each has its own status in an edit: the
time of a repaired key may be held by the blocking policy while its value is free. A marker
therefore shows the two apart: the fill is the value's status, the ring the time's. A variable
that the repair actually changed is shown as *repaired*, whatever its status at the grab said
(frozen at the grab means "no room while the grabbed keys stay where they were", which stops
being true once they move).
"""

# Statuses as the overlay draws them. The first four are the engine's (mien_edit_status);
# REPAIRED is a free variable the last repair moved.
SET, BLOCKING, FROZEN, FREE = 0, 1, 2, 3
REPAIRED = 4

DEFAULT_COLORS = {
    SET: (1.0, 0.85, 0.2, 1.0),         # yellow
    REPAIRED: (1.0, 0.35, 0.85, 1.0),   # magenta
    FREE: (0.3, 0.95, 0.4, 1.0),        # green
    BLOCKING: (0.95, 0.25, 0.25, 1.0),  # red
    FROZEN: (0.35, 0.55, 1.0, 1.0),     # blue
}

# (status, legend label, what it means): the order of the legend
LEGEND = (
    (SET, "Set", "the keys you move"),
    (REPAIRED, "Repaired", "moved by Mien to keep the requirements"),
    (FREE, "Free", "Mien may repair it; not moved"),
    (BLOCKING, "Blocking", "held by the blocking policy"),
    (FROZEN, "Frozen", "the requirements leave it one place"),
)

NAMES = {status: label for status, label, _meaning in LEGEND}

# marker sizes in pixels: the ring (the time's status) and the fill (the value's) inside it
RING_MAX, RING_MIN = 9.0, 3.0
FILL_INSET = 3.0


def marker(time_status, value_status, time_moved=False, value_moved=False):
    """(ring status, fill status) of one key: the time's and the value's, each REPAIRED when
    the repair moved that coordinate of a key it was free to move."""
    ring = REPAIRED if time_moved and time_status != SET else time_status
    fill = REPAIRED if value_moved and value_status != SET else value_status
    return ring, fill


def marker_sizes(key_times, frames_per_pixel):
    """(ring, fill) diameters in pixels for keys this close together: the largest that keeps
    neighbouring markers apart, between RING_MIN and RING_MAX. key_times: the drawn keys'
    times of one channel, sorted; frames_per_pixel: the view's horizontal scale."""
    gap = None
    for a, b in zip(key_times, key_times[1:]):
        d = b - a
        if d > 0 and (gap is None or d < gap):
            gap = d
    ring = RING_MAX
    if gap is not None and frames_per_pixel > 0:
        # one pixel between neighbouring markers
        ring = max(RING_MIN, min(RING_MAX, gap / frames_per_pixel - 1.0))
    return ring, ring - FILL_INSET if ring > FILL_INSET + 1.0 else ring


def moved(before, after, time_tol=1e-6, value_tol=1e-6):
    """(time moved, value moved) between two (t, v) positions."""
    return abs(after[0] - before[0]) > time_tol, abs(after[1] - before[1]) > value_tol
