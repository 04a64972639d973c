"""The insertion region overlay asks the engine only for the visible frames, again only when the
model, the channel or the view beyond what it asked for changes, and not at all for a view too
wide to draw (the panel says so instead)."""
import types

from conftest import make_face, path_of
from mien import overlay as draw


def _context(data_path, t0, t1, width=1000):
    """What insertion_overlay reads of a Graph Editor context: the active curve and a view2d
    showing frames t0..t1 across the region."""
    def region_to_view(x, _y):
        return t0 + (t1 - t0) * x / width, 0.0
    region = types.SimpleNamespace(width=width, type='WINDOW',
                                   view2d=types.SimpleNamespace(region_to_view=region_to_view))
    return types.SimpleNamespace(active_editable_fcurve=types.SimpleNamespace(data_path=data_path),
                                 region=region, area=types.SimpleNamespace(regions=[region]))


def _counting(s):
    """Wraps the session's model so that the test sees each insertion_region query."""
    asked = []
    query = s.model.insertion_region

    def insertion_region(channel, t_from, t_to, capacity=None):
        asked.append((t_from, t_to))
        return query(channel, t_from, t_to, capacity)
    s.model.insertion_region = insertion_region
    return asked


def test_overlay_queries_once_per_model_version_and_view(enable):
    make_face({"JawOpen": [(1, 0.0), (40, 0.5), (80, 0.2)]})
    s = enable()
    asked = _counting(s)
    jaw = path_of("JawOpen")
    first = draw.insertion_overlay(s, _context(jaw, 10, 50))
    assert len(asked) == 1
    lo, hi = asked[0]
    assert lo <= 10 and hi >= 50 and hi - lo <= draw.MAX_REGION_FRAMES
    assert first and all(lo <= t <= hi for t, _vmin, _vmax in first)
    assert draw.insertion_overlay(s, _context(jaw, 12, 52)) == first  # a small pan: no query
    assert len(asked) == 1
    s.version += 1  # the model changed
    draw.insertion_overlay(s, _context(jaw, 12, 52))
    assert len(asked) == 2
    draw.insertion_overlay(s, _context(jaw, 400, 440))  # beyond what was asked
    assert len(asked) == 3
    assert asked[2][0] <= 400 and asked[2][1] >= 440


def test_overlay_does_not_take_a_new_session_for_the_old_one(enable):
    make_face({"JawOpen": [(1, 0.0), (40, 0.5), (80, 0.2)]})
    s = enable()
    jaw = path_of("JawOpen")
    draw.insertion_overlay(s, _context(jaw, 10, 50))
    version = s.version
    # a session rebuilt (after undo) may reach the same version with another model
    s.rollback()
    s.version = version
    asked = _counting(s)
    draw.insertion_overlay(s, _context(jaw, 10, 50))
    assert len(asked) == 1


def test_overlay_draws_nothing_for_a_view_too_wide_and_says_why(enable):
    make_face({"JawOpen": [(1, 0.0), (40, 0.5), (80, 0.2)]})
    s = enable()
    asked = _counting(s)
    jaw = path_of("JawOpen")
    assert draw.insertion_overlay(s, _context(jaw, 0, draw.MAX_REGION_FRAMES + 100)) == []
    assert asked == []
    assert "zoom in" in draw.insertion_status()
    assert draw.insertion_overlay(s, _context(jaw, 0, 100))
    assert draw.insertion_status() == ""
