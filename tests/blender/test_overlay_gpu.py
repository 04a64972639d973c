"""The Graph Editor overlay's sized points and wide lines, drawn offscreen through draw._draw
with the shaders compat picks. Collected where a GPU context can be had in the background
(bpy 5.x: gpu.init(), software OpenGL here); see conftest.py."""
import gpu
import mathutils
import pytest

from mien import compat, overlay as draw

SIZE = 64


def render(kind, coords, size):
    off = gpu.types.GPUOffScreen(SIZE, SIZE)
    with off.bind():
        fb = gpu.state.active_framebuffer_get()
        fb.clear(color=(0.0, 0.0, 0.0, 0.0))
        with gpu.matrix.push_pop():
            gpu.matrix.load_matrix(mathutils.Matrix.Identity(4))
            gpu.matrix.load_projection_matrix(mathutils.Matrix.Identity(4))
            draw._draw(kind, coords, (1.0, 1.0, 1.0, 1.0), size)
        buf = fb.read_color(0, 0, SIZE, SIZE, 4, 0, 'FLOAT')
    off.free()
    buf.dimensions = SIZE * SIZE * 4
    return [[buf[4 * (y * SIZE + x) + 3] > 0.5 for x in range(SIZE)] for y in range(SIZE)]


@pytest.fixture(scope="module", autouse=True)
def gpu_context():
    gpu.init()


def test_sized_shaders_are_used():
    assert compat.SIZED_SHADERS
    assert compat.overlay_shader('POINTS') is not compat.overlay_shader('TRIS')
    assert compat.overlay_shader('LINES') is not compat.overlay_shader('TRIS')


def test_status_dot_is_nine_pixels_wide():
    lit = render('POINTS', [(0.0, 0.0)], 9.0)
    rows = [y for y in range(SIZE) if any(lit[y])]
    cols = [x for x in range(SIZE) if any(lit[y][x] for y in range(SIZE))]
    assert 8 <= len(rows) <= 10 and 8 <= len(cols) <= 10, (len(rows), len(cols))


def test_band_line_is_wider_than_a_hairline():
    thin = render('LINES', [(0.0, -0.8), (0.0, 0.8)], 1.0)
    wide = render('LINES', [(0.0, -0.8), (0.0, 0.8)], 3.0)
    assert sum(thin[SIZE // 2]) <= 2
    assert 3 <= sum(wide[SIZE // 2]) <= 5
