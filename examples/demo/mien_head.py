"""A procedural cartoon head with the 52 ARKit blendshapes as Blender shape keys.

Used by the Mien demo (``examples/demo/demo.py``) and usable on its own:

    blender -b --factory-startup --python-expr \
        "import sys; sys.path.insert(0, 'examples/demo'); import mien_head; mien_head.build_head()"

The head is one mesh (one Key datablock, so Mien sees every channel on one object) made of
parts: skin, hair, ears, neck, eyes (white, iris, pupil), upper and lower lids, brows, nose,
lips, the dark inside of the mouth, upper teeth and a tongue. Every shape key is the
difference between the neutral mesh and the mesh built with changed part parameters (lids,
brows, eye direction) plus smooth displacement fields (mouth, jaw, cheeks, nose). The units:
the head is about 2.3 Blender units tall; the character faces -Y; its left is +X, as in
Blender's .L convention and ARKit's "Left".

Only the Python standard library, numpy (Debian's, which imports in Blender) and bpy.
"""

from __future__ import annotations

import math

import numpy as np

ARKIT_52 = [
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft",
    "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight",
    "jawForward", "jawLeft", "jawRight", "jawOpen",
    "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight",
    "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper",
    "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight",
    "mouthUpperUpLeft", "mouthUpperUpRight",
    "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight",
    "noseSneerLeft", "noseSneerRight",
    "tongueOut",
]

# ----------------------------------------------------------------------------- proportions
RX, RY, RZ = 0.80, 0.92, 1.10          # head ellipsoid radii
EYE_R = 0.155                           # eyeball radius
EYE_X, EYE_Z = 0.30, 0.20               # eye centres at (+-EYE_X, ., EYE_Z)
MOUTH_Z = -0.44                         # mouth line height
MOUTH_A, MOUTH_B = 0.25, 0.028          # half width and half height of the lip path
BROW_Z = 0.44                           # brow base height
LIP_SECTION = 10                        # vertices around the lip tube

MATERIALS = [  # name, base colour (linear RGB), roughness
    ("skin", (0.80, 0.50, 0.38), 0.55),
    ("eye_white", (0.90, 0.88, 0.84), 0.25),
    ("iris", (0.05, 0.16, 0.22), 0.3),
    ("pupil", (0.01, 0.01, 0.01), 0.2),
    ("brow", (0.10, 0.05, 0.025), 0.8),
    ("lips", (0.62, 0.16, 0.15), 0.4),
    ("mouth_in", (0.09, 0.01, 0.01), 0.9),
    ("teeth", (0.88, 0.86, 0.80), 0.3),
    ("hair", (0.035, 0.018, 0.010), 0.6),
    ("tongue", (0.65, 0.20, 0.22), 0.5),
]
MAT = {name: i for i, (name, _c, _r) in enumerate(MATERIALS)}


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _taper(z):
    """Narrowing of the lower face (x scale as a function of height)."""
    t = np.clip(-z / RZ, 0.0, 1.0)
    return 1.0 - 0.30 * t ** 1.4


def head_front_y(x, z):
    """y of the head surface in front (the face side, -Y) at (x, z)."""
    xu = np.asarray(x, dtype=float) / _taper(np.asarray(z, dtype=float))
    inside = 1.0 - (xu / RX) ** 2 - (np.asarray(z, dtype=float) / RZ) ** 2
    return -RY * np.sqrt(np.clip(inside, 0.0, None))


# ----------------------------------------------------------------------------- mesh helpers
class _Builder:
    """Collects the vertices of every part, with face lists and per-face materials."""

    def __init__(self):
        self.verts = []      # list of (n, 3) arrays
        self.faces = []      # list of index tuples (global)
        self.face_mat = []
        self.parts = {}      # part name -> (start, end) vertex range
        self.count = 0

    def add(self, name, verts, faces, mats):
        start = self.count
        self.verts.append(np.asarray(verts, dtype=float).reshape(-1, 3))
        self.faces.extend(tuple(start + i for i in f) for f in faces)
        self.face_mat.extend(mats)
        self.count += len(self.verts[-1])
        self.parts[name] = (start, self.count)

    def array(self):
        return np.concatenate(self.verts, axis=0)


def _grid_faces(nu, nv, wrap_u=False):
    faces = []
    ucount = nu if wrap_u else nu - 1
    for j in range(nv - 1):
        for i in range(ucount):
            i2 = (i + 1) % nu
            faces.append((j * nu + i, j * nu + i2, (j + 1) * nu + i2, (j + 1) * nu + i))
    return faces


def _grid(fn, nu, nv, wrap_u=False):
    """Vertices fn(U, V) on a nu x nv grid of parameters in [0,1] (u fastest)."""
    u = np.linspace(0.0, 1.0, nu, endpoint=not wrap_u)
    v = np.linspace(0.0, 1.0, nv)
    uu, vv = np.meshgrid(u, v)
    pts = fn(uu.ravel(), vv.ravel())
    return pts, _grid_faces(nu, nv, wrap_u)


def _face_centres(pts, faces):
    return np.array([pts[list(f)].mean(axis=0) for f in faces])


# ----------------------------------------------------------------------------- parts
def _head(p):
    def fn(u, v):
        th = 2 * np.pi * u                       # azimuth, 0 = front (-Y)
        ph = 0.03 + v * (np.pi - 0.06)            # polar angle from +Z
        x = RX * np.sin(ph) * np.sin(th)
        y = -RY * np.sin(ph) * np.cos(th)
        z = RZ * np.cos(ph)
        # chin: the lower front pushed forward a little, the back of the skull rounder
        chin = _smoothstep(-0.35, -0.95, z) * _smoothstep(-0.2, -0.7, y)
        y = y - 0.06 * chin
        x = x * _taper(z)
        return np.stack([x, y, z], axis=1)
    pts, faces = _grid(fn, 96, 80, wrap_u=True)
    return pts, faces, [MAT["skin"]] * len(faces)


def _hair(p):
    def fn(u, v):
        th = 2 * np.pi * u
        front = 0.5 * (1 + np.cos(th))            # 1 at the front, 0 at the back
        edge = np.radians(50 + 62 * (1 - front) ** 1.2)
        ph = 0.03 + v * (edge - 0.03)
        s = 1.045
        x = s * RX * np.sin(ph) * np.sin(th)
        y = -s * RY * np.sin(ph) * np.cos(th)
        z = s * RZ * np.cos(ph) + 0.02
        x = x * _taper(z)
        return np.stack([x, y, z], axis=1)
    pts, faces = _grid(fn, 72, 16, wrap_u=True)
    return pts, faces, [MAT["hair"]] * len(faces)


def _ellipsoid(centre, radii, nu=24, nv=14, mat="skin", axis_front=False):
    cx, cy, cz = centre
    rx, ry, rz = radii

    def fn(u, v):
        th = 2 * np.pi * u
        ph = 0.02 + v * (np.pi - 0.04)
        if axis_front:   # pole along -Y
            x = np.sin(ph) * np.cos(th)
            y = -np.cos(ph)
            z = np.sin(ph) * np.sin(th)
        else:
            x = np.sin(ph) * np.sin(th)
            y = -np.sin(ph) * np.cos(th)
            z = np.cos(ph)
        return np.stack([cx + rx * x, cy + ry * y, cz + rz * z], axis=1)
    pts, faces = _grid(fn, nu, nv, wrap_u=True)
    return pts, faces, [MAT[mat]] * len(faces)


def _eye_centre(side):
    x = side * EYE_X
    return np.array([x, float(head_front_y(x, EYE_Z)) + 0.085, EYE_Z])


def _eye(side, p):
    """Eyeball with its pole (the pupil) looking along -Y, turned by yaw/pitch (radians)."""
    c = _eye_centre(side)
    yaw, pitch = p.get("yaw", 0.0), p.get("pitch", 0.0)

    def local(u, v):
        th = 2 * np.pi * u
        ph = v * np.pi
        return np.stack([np.sin(ph) * np.cos(th), -np.cos(ph), np.sin(ph) * np.sin(th)], axis=1)
    pts, faces = _grid(local, 32, 24, wrap_u=True)
    cen = _face_centres(pts, faces)
    ang = np.arccos(np.clip(-cen[:, 1] / np.linalg.norm(cen, axis=1), -1, 1))
    mats = [MAT["pupil"] if a < 0.17 else MAT["iris"] if a < 0.42 else MAT["eye_white"] for a in ang]
    # pitch about X (positive looks up), then yaw about Z (positive looks to +X)
    cp, sp = math.cos(pitch), math.sin(pitch)
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    y, z = y * cp - z * sp, y * sp + z * cp
    cy_, sy_ = math.cos(yaw), math.sin(yaw)
    x, y = x * cy_ - y * sy_, x * sy_ + y * cy_
    pts = np.stack([x, y, z], axis=1) * EYE_R + c
    return pts, faces, mats


def _lid(side, p, upper):
    """A lid: a spherical cap around the eye from the top (or bottom) down to its edge angle."""
    c = _eye_centre(side)
    r = EYE_R * (1.20 if upper else 1.14)
    edge = np.radians(p["edge"])
    sign = 1.0 if upper else -1.0

    def fn(u, v):
        al = (u - 0.5) * np.radians(170)
        ph = 0.12 + v * (edge - 0.12)
        x = np.sin(ph) * np.sin(al)
        y = -np.sin(ph) * np.cos(al)
        z = sign * np.cos(ph)
        return c + r * np.stack([x, y, z], axis=1)
    nu, nv = 24, 14
    pts, faces = _grid(fn, nu, nv)
    mats = [MAT["skin"]] * len(faces)
    if upper:   # the last row of faces is the lash line
        mats = [MAT["brow"] if k >= (nv - 2) * (nu - 1) else MAT["skin"] for k in range(len(faces))]
    else:
        faces = [tuple(reversed(f)) for f in faces]
    return pts, faces, mats


def _brow(side, p):
    """A brow: a flattened tube on the forehead from the inner (u=0) to the outer end."""
    inner, outer, down = p.get("inner", 0.0), p.get("outer", 0.0), p.get("down", 0.0)
    nu, nc = 20, 8

    u = np.linspace(0.0, 1.0, nu)
    lift = 0.10 * inner * (1 - u) ** 1.5 + 0.09 * outer * u ** 1.5 - down * (0.045 + 0.035 * (1 - u))
    x = side * (0.09 + 0.36 * u - 0.035 * down * (1 - u))
    z = BROW_Z + 0.055 * np.sin(np.pi * (0.15 + 0.8 * u)) - 0.03 * u + lift
    y = head_front_y(x, z) - 0.012
    half_h = 0.030 - 0.014 * u           # thicker at the inner end
    half_d = 0.018
    s = np.linspace(0, 2 * np.pi, nc, endpoint=False)
    pts = []
    for i in range(nu):
        for k in range(nc):
            pts.append((x[i], y[i] - half_d * math.sin(s[k]), z[i] + half_h[i] * math.cos(s[k])))
    faces = []
    for i in range(nu - 1):
        for k in range(nc):
            k2 = (k + 1) % nc
            faces.append((i * nc + k, i * nc + k2, (i + 1) * nc + k2, (i + 1) * nc + k))
    faces.append(tuple(range(nc)))
    faces.append(tuple(range(nu * nc - 1, (nu - 1) * nc - 1, -1)))
    if side < 0:
        faces = [tuple(reversed(f)) for f in faces]
    return np.array(pts), faces, [MAT["brow"]] * len(faces)


def _lips(p):
    """Closed tube around an elliptic path: upper lip above MOUTH_Z, lower lip below."""
    nt, nc = 64, LIP_SECTION
    t = np.linspace(0, 2 * np.pi, nt, endpoint=False)
    bow = 1.0 + 0.25 * np.clip(np.sin(t), 0, None)        # fuller upper lip
    px = MOUTH_A * np.cos(t)
    pz = MOUTH_Z + MOUTH_B * np.sin(t) * bow
    py = head_front_y(px, pz) - 0.022
    r = 0.012 + 0.022 * np.abs(np.sin(t)) ** 0.8
    nx, nz = MOUTH_B * np.cos(t), MOUTH_A * np.sin(t)
    nn = np.hypot(nx, nz)
    nx, nz = nx / nn, nz / nn
    s = np.linspace(0, 2 * np.pi, nc, endpoint=False)
    pts = []
    for i in range(nt):
        for k in range(nc):
            cs, sn = math.cos(s[k]), math.sin(s[k])
            pts.append((px[i] + r[i] * cs * nx[i], py[i] - 0.8 * r[i] * sn, pz[i] + r[i] * cs * nz[i]))
    faces = []
    for i in range(nt):
        i2 = (i + 1) % nt
        for k in range(nc):
            k2 = (k + 1) % nc
            faces.append((i * nc + k, i2 * nc + k, i2 * nc + k2, i * nc + k2))
    return np.array(pts), faces, [MAT["lips"]] * len(faces)


def _mouth_inside(p):
    def fn(u, v):
        t = 2 * np.pi * u
        rho = 0.02 + 0.98 * v
        x = 0.98 * MOUTH_A * rho * np.cos(t)
        z = MOUTH_Z + MOUTH_B * rho * np.sin(t)
        y = head_front_y(x, z) - 0.004
        return np.stack([x, y, z], axis=1)
    pts, faces = _grid(fn, 48, 8, wrap_u=True)
    return pts, faces, [MAT["mouth_in"]] * len(faces)


def _teeth(p):
    def fn(u, v):
        x = (u - 0.5) * 1.35 * MOUTH_A
        z = MOUTH_Z - 0.004 + v * 0.05
        y = head_front_y(x, z) - 0.009
        return np.stack([x, y, z], axis=1)
    pts, faces = _grid(fn, 16, 3)
    return pts, faces, [MAT["teeth"]] * len(faces)


def _tongue(p):
    y0 = float(head_front_y(0.0, MOUTH_Z)) + 0.16
    return _ellipsoid((0.0, y0, MOUTH_Z - 0.01), (0.11, 0.13, 0.028), 20, 10, "tongue")


def _nose(p):
    y0 = float(head_front_y(0.0, -0.05))
    a = _ellipsoid((0.0, y0 + 0.015, -0.06), (0.075, 0.10, 0.17), 20, 14)
    b = _ellipsoid((0.065, y0 + 0.045, -0.17), (0.055, 0.055, 0.045), 14, 8)
    c = _ellipsoid((-0.065, y0 + 0.045, -0.17), (0.055, 0.055, 0.045), 14, 8)
    return a, b, c


def _ear(side):
    x = side * RX * _taper(0.0) * 0.99
    return _ellipsoid((x, 0.08, 0.02), (0.06, 0.15, 0.24), 16, 10)


def _neck():
    def fn(u, v):
        th = 2 * np.pi * u
        z = -1.75 + v * 1.1
        return np.stack([0.46 * np.sin(th), 0.12 - 0.42 * np.cos(th), z], axis=1)
    pts, faces = _grid(fn, 32, 6, wrap_u=True)
    return pts, faces, [MAT["skin"]] * len(faces)


NEUTRAL = {
    "eye_L": {}, "eye_R": {},
    "lid_up_L": {"edge": 58.0}, "lid_up_R": {"edge": 58.0},
    "lid_lo_L": {"edge": 52.0}, "lid_lo_R": {"edge": 52.0},
    "brow_L": {}, "brow_R": {},
}


def _build_parts(params):
    b = _Builder()
    b.add("head", *_head({}))
    b.add("hair", *_hair({}))
    b.add("neck", *_neck())
    b.add("ear_L", *_ear(1))
    b.add("ear_R", *_ear(-1))
    for side, s in ((1, "L"), (-1, "R")):
        b.add("eye_" + s, *_eye(side, params["eye_" + s]))
        b.add("lid_up_" + s, *_lid(side, params["lid_up_" + s], True))
        b.add("lid_lo_" + s, *_lid(side, params["lid_lo_" + s], False))
        b.add("brow_" + s, *_brow(side, params["brow_" + s]))
    nose, wing_l, wing_r = _nose({})
    b.add("nose", *nose)
    b.add("nose_wing_L", *wing_l)
    b.add("nose_wing_R", *wing_r)
    b.add("lips", *_lips({}))
    b.add("mouth_in", *_mouth_inside({}))
    b.add("teeth", *_teeth({}))
    b.add("tongue", *_tongue({}))
    return b


# ----------------------------------------------------------------------------- shape keys
def _gauss(P, c, s):
    d = P - np.asarray(c, dtype=float)
    return np.exp(-np.sum(d * d, axis=1) / (2 * s * s))


class _Fields:
    """Per-vertex masks of the neutral mesh used by the displacement fields."""

    def __init__(self, P, parts):
        self.P = P
        n = len(P)
        self.mask = {}
        for name, (a, e) in parts.items():
            m = np.zeros(n)
            m[a:e] = 1.0
            self.mask[name] = m
        m = self.mask
        self.mouth = m["lips"] + m["mouth_in"]                  # parts that open and shape
        self.skin = m["head"] + m["neck"]
        x, y, z = P[:, 0], P[:, 1], P[:, 2]
        # the lips move as rigid rings: weigh each lip vertex by the height of its ring's centre
        a, e = parts["lips"]
        rings = P[a:e].reshape(-1, LIP_SECTION, 3).mean(axis=1)
        z = z.copy()
        z[a:e] = np.repeat(rings[:, 2], LIP_SECTION)
        front = _smoothstep(-0.1, -0.55, y)
        # the jaw: everything in front below the mouth line, fading towards the ears
        below = _smoothstep(MOUTH_Z + 0.005, MOUTH_Z - 0.045, z)
        self.jaw = below * np.maximum(front, self.mouth) * _smoothstep(0.75, 0.35, np.abs(x)) * (1 - m["teeth"])
        self.jaw = np.maximum(self.jaw, m["tongue"])
        self.lower = _smoothstep(MOUTH_Z + 0.003, MOUTH_Z - 0.02, z) * self.mouth
        self.upper = _smoothstep(MOUTH_Z - 0.003, MOUTH_Z + 0.02, z) * self.mouth
        near_mouth = _gauss(P, (0, head_front_y(0, MOUTH_Z), MOUTH_Z), 0.16) * self.skin
        self.mouth_region = np.maximum(self.mouth + m["teeth"], near_mouth)

    def corner(self, side, s_skin=0.09):
        """Weight of the mouth corner on one side: lips by x, skin by distance."""
        x = self.P[:, 0]
        lips = np.clip(side * x / MOUTH_A, 0, 1) ** 2 * self.mouth
        c = (side * MOUTH_A, float(head_front_y(MOUTH_A, MOUTH_Z)), MOUTH_Z)
        skin = _gauss(self.P, c, s_skin) * self.skin
        return np.maximum(lips, skin)

    def side(self, side):
        return _smoothstep(-0.3 * MOUTH_A, 0.6 * MOUTH_A, side * self.P[:, 0])


def _vec(w, d):
    return w[:, None] * np.asarray(d, dtype=float)[None, :]


def _field_keys(F):
    """Shape keys made of displacement fields: name -> (n, 3) offsets."""
    P = F.P
    x, z = P[:, 0], P[:, 2]
    keys = {}
    # the skin stretched between the lips when the jaw opens is pushed back into a cavity
    x_in = _smoothstep(MOUTH_A * 1.05, MOUTH_A * 0.6, np.abs(x))
    cavity = 4 * F.jaw * (1 - F.jaw) * x_in * F.skin
    keys["jawOpen"] = _vec(F.jaw, (0, 0.0, -0.19)) + _vec(cavity, (0, 0.12, 0)) + _vec(
        F.jaw * (F.mouth + F.mask["teeth"]), (0, -0.01, 0))
    keys["jawForward"] = _vec(F.jaw, (0, -0.06, 0))
    keys["jawLeft"] = _vec(F.jaw, (0.07, 0, 0))
    keys["jawRight"] = _vec(F.jaw, (-0.07, 0, 0))
    keys["mouthClose"] = _vec(F.lower * (F.jaw > 0.5), (0, -0.035, 0.19)) + _vec(F.upper, (0, 0, -0.01))
    for side, s in ((1, "Left"), (-1, "Right")):
        cw = F.corner(side)
        keys["mouthSmile" + s] = _vec(cw, (side * 0.045, 0.03, 0.11)) + _vec(
            _gauss(P, (side * 0.30, head_front_y(0.30, -0.22), -0.22), 0.11) * F.skin, (0, -0.025, 0.03))
        keys["mouthFrown" + s] = _vec(cw, (side * 0.01, 0.0, -0.055))
        keys["mouthDimple" + s] = _vec(cw, (side * 0.03, 0.035, 0.0))
        keys["mouthStretch" + s] = _vec(cw, (side * 0.055, 0.01, -0.02))
        press = F.side(side) * F.mouth
        keys["mouthPress" + s] = np.stack([0 * x, 0.01 * press, -0.45 * (z - MOUTH_Z) * press], axis=1)
        keys["mouthLowerDown" + s] = _vec(F.lower * F.side(side), (0, 0.0, -0.055))
        keys["mouthUpperUp" + s] = _vec(F.upper * F.side(side), (0, 0.0, 0.045))
        keys["cheekSquint" + s] = _vec(
            _gauss(P, (side * 0.30, head_front_y(0.30, 0.0), 0.0), 0.09) * F.skin, (0, -0.015, 0.045))
        keys["noseSneer" + s] = _vec(
            np.maximum(_gauss(P, (side * 0.065, head_front_y(0.065, -0.15) - 0.03, -0.15), 0.06)
                       * (F.skin + F.mask["nose"] + F.mask["nose_wing_" + s[0]]),
                       F.mask["nose_wing_" + s[0]]), (side * 0.005, 0.0, 0.04))
    keys["mouthLeft"] = _vec(F.mouth_region, (0.07, 0, 0))
    keys["mouthRight"] = _vec(F.mouth_region, (-0.07, 0, 0))
    keys["mouthFunnel"] = F.mouth[:, None] * np.stack(
        [-0.28 * x, -0.055 * (1 - 0.5 * np.clip(x / MOUTH_A, -1, 1) ** 2),
         0.035 * np.tanh((z - MOUTH_Z) / 0.015)], axis=1)
    keys["mouthPucker"] = F.mouth_region[:, None] * np.stack(
        [-0.45 * x * F.mouth - 0.15 * x * (1 - F.mouth), np.full_like(x, -0.07),
         -0.35 * (z - MOUTH_Z) * F.mouth], axis=1)
    keys["mouthRollLower"] = _vec(F.lower, (0, 0.03, 0.018))
    keys["mouthRollUpper"] = _vec(F.upper, (0, 0.03, -0.018))
    keys["mouthShrugLower"] = _vec(np.maximum(F.lower, 0.6 * F.jaw * F.skin), (0, -0.01, 0.03))
    keys["mouthShrugUpper"] = _vec(F.upper, (0, -0.01, 0.025))
    keys["cheekPuff"] = (
        _vec(_gauss(P, (0.36, head_front_y(0.36, -0.32), -0.32), 0.12) * F.skin, (0.07, -0.05, 0))
        + _vec(_gauss(P, (-0.36, head_front_y(0.36, -0.32), -0.32), 0.12) * F.skin, (-0.07, -0.05, 0)))
    keys["tongueOut"] = _vec(F.mask["tongue"], (0, -0.24, -0.035))
    return keys


def _param_keys():
    """Shape keys made by rebuilding parts with changed parameters: name -> params."""
    keys = {}
    look = math.radians(24)
    for side, s, S in ((1, "Left", "L"), (-1, "Right", "R")):
        keys["eyeBlink" + s] = {"lid_up_" + S: {"edge": 126.0}, "lid_lo_" + S: {"edge": 58.0}}
        keys["eyeWide" + s] = {"lid_up_" + S: {"edge": 34.0}, "lid_lo_" + S: {"edge": 44.0}}
        keys["eyeSquint" + s] = {"lid_up_" + S: {"edge": 70.0}, "lid_lo_" + S: {"edge": 68.0}}
        keys["cheekSquint" + s] = {"lid_lo_" + S: {"edge": 66.0}}
        keys["eyeLookUp" + s] = {"eye_" + S: {"pitch": look * 0.8}}
        keys["eyeLookDown" + s] = {"eye_" + S: {"pitch": -look * 0.8}}
        keys["eyeLookIn" + s] = {"eye_" + S: {"yaw": -side * look}}
        keys["eyeLookOut" + s] = {"eye_" + S: {"yaw": side * look}}
        keys["browDown" + s] = {"brow_" + S: {"down": 1.0}}
        keys["browOuterUp" + s] = {"brow_" + S: {"outer": 1.0}}
    keys["browInnerUp"] = {"brow_L": {"inner": 1.0}, "brow_R": {"inner": 1.0}}
    return keys


def head_geometry():
    """(verts (n,3), faces, face materials, {key name: verts (n,3)}) for all 52 ARKit keys."""
    base = _build_parts(NEUTRAL)
    P = base.array()
    F = _Fields(P, base.parts)
    fields = _field_keys(F)
    params = _param_keys()
    shapes = {}
    for name in ARKIT_52:
        D = np.zeros_like(P)
        if name in params:
            p = {k: dict(v) for k, v in NEUTRAL.items()}
            for part, over in params[name].items():
                p[part].update(over)
            D += _build_parts(p).array() - P
        if name in fields:
            D += fields[name]
        shapes[name] = P + D
    return P, base.faces, base.face_mat, shapes


def _material(bpy, name, colour, rough):
    mat = bpy.data.materials.get("Mien " + name) or bpy.data.materials.new("Mien " + name)
    mat.diffuse_color = (*colour, 1.0)
    mat.roughness = rough
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
        bsdf.inputs["Roughness"].default_value = rough
        # the subsurface weight, "Subsurface" before Blender 4.0
        sss = bsdf.inputs.get("Subsurface Weight") or bsdf.inputs.get("Subsurface")
        if name == "skin" and sss is not None:
            sss.default_value = 0.0
    return mat


def build_head(name="MienHead", collection=None):
    """Create the head object with its shape keys in the current scene and return it."""
    import bpy

    P, faces, face_mat, shapes = head_geometry()
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in P], [], faces)
    mesh.update()
    for mname, colour, rough in MATERIALS:
        mesh.materials.append(_material(bpy, mname, colour, rough))
    mesh.polygons.foreach_set("material_index", face_mat)
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    obj = bpy.data.objects.new(name, mesh)
    (collection or bpy.context.scene.collection).objects.link(obj)
    obj.shape_key_add(name="Basis", from_mix=False)
    for key in ARKIT_52:
        kb = obj.shape_key_add(name=key, from_mix=False)
        kb.slider_min, kb.slider_max = 0.0, 1.0
        kb.value = 0.0  # neutral until animated (Blender 5.x gives a new shape key 1.0)
        kb.data.foreach_set("co", shapes[key].astype(np.float32).ravel())
    mesh.shape_keys.name = name + "Key"
    return obj
