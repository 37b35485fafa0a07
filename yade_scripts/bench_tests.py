"""Virtual replicas of the paper's bench tests: inclined-plane sliding and rolling, drop test.

Usage (module form of yade: opens no network port; prints one JSON object)::

    /usr/bin/python3 yade_scripts/bench_tests.py sliding --pair qq|qp [--repeats N] [--seed S]
        [--params FILE.json] [--profile NAME] [--orientation random|flat|edge|pointdown]
        [--rate-deg-s W] [--max-tilt-deg B] [--planar] [--rest-edge K] [--set KEY=VALUE ...]
    /usr/bin/python3 yade_scripts/bench_tests.py rolling ...   (same options; default orientation edge)
    /usr/bin/python3 yade_scripts/bench_tests.py drop --pair qq|qp [--height H] ...

Every scene is built with ``quinoa.Model`` -- the grain, materials, Hertz-Mindlin
functors, clump mass fix and quinoa-PLA rolling correction of the repose test.
Without ``--params`` the inputs are the paper's measured coefficients (static
friction, rolling friction, restitution of quinoa-quinoa and quinoa-PLA, read from
``doe_tables/measured.csv``) and Table 2's middle Poisson's ratios;
the profile (default ``paper``) supplies moduli, density, grain size and the
time-step fraction.  Each test is then measured the lab's way and reported
beside its input coefficient and the paper's measurement.

Tilt tests (``sliding``, ``rolling``): the plate stays horizontal and gravity
is turned about the y axis (down-slope is +x), first at 10 times ``--rate-deg-s``
(pilot), then again from a snapshot taken at least 3 degrees before the
pilot's onset at ``--rate-deg-s``.  Onset: a motion -- the grain's centre of
mass faster than 10 grain lengths x the tilt rate, faster than any creep --
that carries the centre 0.1 grain length; the onset angle is the plate angle
at the motion's start (the last check slower than 1 grain length x the tilt
rate).  Motion: ``roll`` when the grain's rotation about axes in the plate, times the
height of its centre above its contacts, is at least 0.7 of its displacement,
``slide`` below 0.3, ``mixed`` between.  The quinoa-quinoa plate is a dense
random layer of fixed grains lying flat on a PLA backing ("adhesive plate").

``--set KEY=VALUE`` sets any parameter last (e.g. ``grain_spheres=12``: a grain of 12
member spheres).  ``--planar`` keeps the tested grain in the x-z plane (its y translation
and its rotations about x and z blocked): an edge-on grain then rolls about its thickness
axis only and cannot fall over sideways -- the test of the rim's shape alone, at mu_r = 0.
``--rest-edge K`` releases an edge-on grain level on the edge of members K and K+1.

Drop test: the grain falls a height H (its centre of mass, from release to the
first contact) with a random orientation and no spin; h is the rebound apex of
its centre of mass above its height at first contact; e = sqrt(h/H).

Exit status: 0 done, 2 bad input.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import params as P  # noqa: E402  (pure Python: validation before yade loads)
import reference as R  # noqa: E402  (pure Python: doe_tables/measured.csv)
import quinoa as Q  # noqa: E402
import numpy as np  # noqa: E402
from yade import Quaternion, Vector3  # noqa: E402
from yade.wrapper import InsertionSortCollider, NewtonIntegrator, PyRunner  # noqa: E402

O = Q.O
MAIN = sys.modules["__main__"].__dict__  # PyRunner commands are evaluated in __main__

# The paper's measurement each test replicates: its row of doe_tables/measured.csv (seed paper,
# "Determination of the friction coefficient" and "... restitution coefficient").
MEASUREMENT_ID: dict[tuple[str, str], str] = {
    ("sliding", "qq"): "static_friction_qq", ("sliding", "qp"): "static_friction_qp",
    ("rolling", "qq"): "rolling_friction_qq", ("rolling", "qp"): "rolling_friction_qp",
    ("drop", "qq"): "restitution_qq", ("drop", "qp"): "restitution_qp",
}
MEASURED: dict[tuple[str, str], float] = {test: R.measured(mid) for test, mid in MEASUREMENT_ID.items()}
PAPER_REPEATS: dict[tuple[str, str], int] = {
    test: int(R.measured_row(mid)["n_repeats"]) for test, mid in MEASUREMENT_ID.items()}
# The input each test replicates.
INPUT_KEY: dict[tuple[str, str], str] = {
    ("sliding", "qq"): "mu_s_qq", ("sliding", "qp"): "mu_s_qp",
    ("rolling", "qq"): "mu_r_qq", ("rolling", "qp"): "mu_r_qp",
    ("drop", "qq"): "restitution_qq", ("drop", "qp"): "restitution_qp",
}
# Default inputs: the measured coefficients, Poisson's ratios at Table 2's middle levels.
MEASURED_INPUTS: dict[str, float] = {
    "poisson_quinoa": P.TABLE2_MIDDLE["poisson_quinoa"], "poisson_pla": P.TABLE2_MIDDLE["poisson_pla"],
    **{INPUT_KEY[test]: value for test, value in MEASURED.items()},
}

# -- protocol (every length in grain lengths L unless the name says otherwise) -----------
PLACE_GAP = 0.1            # tilt tests: lowest point released this far above its first contact
REST_KE = 1e-8             # at rest: kinetic energy / (m g L) below this ...
REST_WINDOW_S = 0.02       # ... for this long
SETTLE_MAX_S = 0.5         # bound on settling; the tilt then starts anyway (reported)
START_SPEED = 10.0         # a motion: centre faster than this x L x tilt rate (creep is slower) ...
REST_SPEED = 1.0           # ... starting at the last check slower than this x L x tilt rate ...
ONSET_CONFIRM = 0.1        # ... is the onset once it has carried the centre this far
PILOT_FACTOR = 10.0        # the pilot tilt is this many times faster
SNAPSHOT_DEG = 1.0         # pilot snapshots every degree ...
MARGIN_DEG = 3.0           # ... the slow tilt restarts from one at least this far before onset
CHECK_S = 1e-4             # simulated time between checks of the tilt tests
ROLL_RATIO = (0.3, 0.7)    # slide below, roll above, mixed between
FLAT_DEG, EDGE_DEG = 20.0, 70.0  # rest pose: thickness axis within 20 deg of vertical = flat
DROP_GAP = 0.02            # drop test: the fall is simulated from this far above first contact
DIRECT_RATIO = 0.25        # "direct" rebound: horizontal / vertical speed after it below this
BED_CELLS = 6              # quinoa-quinoa plate: 6 x 6 glued grains, lattice spacing --bed-spacing L ...
BED_SWEEPS = 60            # ... shuffled by this many Monte-Carlo sweeps ...
BED_STEP = 0.25            # ... of moves up to this far (and 0.5 rad of yaw)
BED_SPACING = 1.05         # default spacing: 79 % of the plate covered, grains 0.06 L off the lattice
# Collider masks: bodies touch when their masks share a bit; the glued members (BED_MASK)
# are also kept from touching each other (avoidSelfInteractionMask).
BED_MASK, GRAIN_MASK = 2, 3


@dataclass(frozen=True)
class Protocol:
    """The choices a user may change (command-line options), with their defaults."""

    orientation: str = "random"   # release orientation (``orientation``)
    rate_deg_s: float = 2.0       # tilt tests: slow tilt rate [deg/s]
    max_tilt_deg: float = 80.0    # tilt tests: 'no onset' beyond [deg]
    height_m: float = 0.02        # drop test: fall height H [m]
    bed_spacing: float = BED_SPACING  # quinoa-quinoa plate: lattice spacing [grain lengths]
    planar: bool = False          # tilt tests: the grain moves in the x-z plane only (``--planar``)
    rest_edge: int | None = None  # edge orientation: released level on members k, k+1 (``--rest-edge``)


# -- inputs ------------------------------------------------------------------------------
def load_inputs(path: Path | None, profile: str | None, seed: int | None,
                overrides: dict | None = None) -> dict:
    """Resolve the parameter set: a file as for ``repose.py``, or the measured coefficients.

    Parameters
    ----------
    path : Path or None
        JSON parameter file giving the eight Table-2 factors (``params.resolve``).
    profile : str or None
        Profile name; overrides the file's ``profile`` (default ``paper``).
    seed : int or None
        Overrides the parameter set's ``seed``.
    overrides : dict or None
        Keys of ``params.SPECS`` set last (``--set``, e.g. ``grain_spheres=12``).

    Raises
    ------
    params.ParamError
        Unreadable file or a value outside its range.
    """
    if path is None:
        raw: dict = dict(MEASURED_INPUTS)
    else:
        raw = P.read_file(path)
    if profile is not None:
        raw["profile"] = profile
    if seed is not None:
        raw["seed"] = seed
    raw.update(overrides or {})
    return P.resolve(raw)


def parse_set(items: list[str]) -> dict:
    """``KEY=VALUE`` strings (``--set``) as a dict of numbers; ``params.ParamError`` if malformed."""
    out: dict = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise P.ParamError(f"--set {item!r} must be KEY=VALUE")
        if key not in P.SPECS:
            raise P.ParamError(f"--set: unknown key {key!r}; allowed keys: {', '.join(P.SPECS)}")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            raise P.ParamError(f"--set {key}={text!r}: the value must be a number")
        out[key] = value
    return out


# -- geometry helpers ----------------------------------------------------------------------
def yaw_quat(psi: float) -> np.ndarray:
    """Rotation by ``psi`` [rad] about the vertical, as (w, x, y, z)."""
    return np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate the rows of ``v`` (n x 3) by the unit quaternion ``q`` (w, x, y, z)."""
    w, u = q[0], np.asarray(q[1:])
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def orientation(kind: str, rng: np.random.Generator, spin: float | None = None) -> np.ndarray:
    """A release orientation (w, x, y, z) of the grain frame (x length, y width, z thickness).

    ``random``: uniform over rotations.  ``flat``: lying on its face, random yaw.
    ``edge``: on its rim, ring plane vertical and along the slope (x-z), random
    spin about the ring's axis (or ``spin`` [rad]; the random one is drawn anyway,
    so later draws do not change).  ``pointdown``: the member at -x straight below
    the centre of mass (the contact normal passes through it), random yaw.
    """
    if kind == "random":
        return Q.random_quaternions(rng, 1)[0]
    if kind == "flat":
        return yaw_quat(rng.uniform(0.0, 2 * math.pi))
    if kind == "edge":
        s = math.sqrt(0.5)
        drawn = rng.uniform(0.0, 2 * math.pi)
        spin = drawn if spin is None else spin
        return quat_mul(np.array([s, s, 0.0, 0.0]), yaw_quat(spin))  # +90 deg about x: z -> -y
    if kind == "pointdown":
        s = math.sqrt(0.5)
        return quat_mul(yaw_quat(rng.uniform(0.0, 2 * math.pi)), np.array([s, 0.0, -s, 0.0]))
    raise ValueError(f"unknown orientation {kind!r}")


def edge_spin(template: list, k: int) -> float:
    """Spin [rad] of the ``edge`` orientation that puts the edge of members k, k+1 level, at the bottom.

    The edge orientation maps a grain-frame direction at angle phi in the mid-plane to
    (cos(phi + spin), 0, sin(phi + spin)): the edge's outward normal must point down.
    Member k+1 then lies downhill (+x), member k uphill.
    """
    c = np.array([m[0] for m in template])[:, :2]
    p0, p1 = c[k % len(c)], c[(k + 1) % len(c)]
    normal = np.array([p1[1] - p0[1], p0[0] - p1[0]])
    if normal @ (p0 + p1) < 0:
        normal = -normal
    return -0.5 * math.pi - math.atan2(normal[1], normal[0])


def bed_layout(m: Q.Model, rng: np.random.Generator, spacing: float) -> np.ndarray:
    """Centres and yaws (x, y, psi) of a dense random layer of grains lying flat.

    Start from a triangular lattice of spacing ``spacing`` L (at 1 L any yaw
    fits: every member lies within L/2 of the grain's centre), give each grain
    a random yaw, then shuffle positions and yaws by hard-particle Monte Carlo
    sweeps (a move is kept when it overlaps nothing and stays in the patch).
    Spacing 1.0 covers 86 % of the plate but leaves the lattice in place
    (jammed); 1.05 covers 79 % with grains 0.06 L off their sites; 1.1, 71 %
    and 0.15 L.  A grain on top rests on grains, not on the backing (checked:
    ``touched_backing``), as on a plate densely coated with glued grains.
    """
    L = m.p["grain_length"]
    tmpl = np.array([c for c, _ in m.template])
    r = m.r_member
    pts = [((i + 0.5 * (j % 2)) * spacing * L, j * spacing * L * math.sqrt(3) / 2)
           for j in range(BED_CELLS) for i in range(BED_CELLS)]
    xy = np.array(pts) - np.mean(pts, axis=0)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    psi = rng.uniform(0.0, 2 * math.pi, len(xy))

    def members(c: np.ndarray, a: float) -> np.ndarray:
        return rotate(yaw_quat(a), tmpl)[:, :2] + c

    mem = np.array([members(xy[k], psi[k]) for k in range(len(xy))])
    for _ in range(BED_SWEEPS):
        for k in rng.permutation(len(xy)):
            c = xy[k] + rng.uniform(-BED_STEP * L, BED_STEP * L, 2)
            a = psi[k] + rng.uniform(-0.5, 0.5)
            if np.any(c < lo) or np.any(c > hi):
                continue
            trial = members(c, a)
            others = np.delete(mem, k, axis=0).reshape(-1, 2)
            d2 = ((trial[:, None, :] - others[None, :, :]) ** 2).sum(axis=2)
            if d2.min() >= (2 * r) ** 2:
                xy[k], psi[k], mem[k] = c, a, trial
    return np.column_stack([xy, psi])


class Scene:
    """One plate (PLA facet, or glued quinoa grains on a PLA backing) and one free grain.

    Parameters
    ----------
    m : quinoa.Model
        The study's model (materials and engines).
    pair : {"qq", "qp"}
        Quinoa-quinoa (glued-grain plate) or quinoa-PLA (bare PLA plate).
    rng : numpy.random.Generator
        Random layout of the glued grains.
    bed_spacing : float
        Lattice spacing of the glued grains [grain lengths] (``bed_layout``).
    """

    def __init__(self, m: Q.Model, pair: str, rng: np.random.Generator, bed_spacing: float) -> None:
        self.m = m
        half = 0.05
        # One large triangle: no seams under the grain.
        self.facets = [Q.facet([(-half, -half, 0.0), (3 * half, -half, 0.0), (-half, 3 * half, 0.0)], m.pla)]
        self.bed = np.zeros((0, 3))
        self.bed_ids: list[int] = []
        if pair == "qq":
            r = m.r_member
            tmpl = np.array([c for c, _ in m.template])
            centres = []
            for x, y, psi in bed_layout(m, rng, bed_spacing):
                centres.extend(rotate(yaw_quat(psi), tmpl) + np.array([x, y, r]))
            self.bed = np.array(centres)
            # Glued grains: fixed member spheres (a fixed body's partner mass is the grain's in Mindlin
            # damping).  Mask BED_MASK, excluded among themselves by the collider: no bed-bed contacts.
            self.bed_ids = [O.bodies.append(Q.utils.sphere(tuple(c), r, material=m.quinoa, fixed=True,
                                                           mask=BED_MASK)) for c in self.bed]
        self.grain: int | None = None
        self.members: list[int] = []

    def contact_height(self, q: np.ndarray, xy: tuple[float, float]) -> float:
        """Height of the grain's centre of mass at its first contact when lowered vertically at ``xy``."""
        r = self.m.r_member
        off = rotate(q, np.array([c for c, _ in self.m.template]))
        z = float(np.max(r - off[:, 2]))  # the PLA plane z = 0
        if len(self.bed):
            rel = off[:, None, :2] + np.asarray(xy) - self.bed[None, :, :2]
            rho2 = (rel ** 2).sum(axis=2)
            touch = rho2 < (2 * r) ** 2
            if touch.any():
                dz = np.sqrt(np.where(touch, (2 * r) ** 2 - rho2, 0.0))
                zc = self.bed[None, :, 2] + dz - off[:, None, 2]
                z = max(z, float(zc[touch].max()))
        return z

    def add_grain(self, q: np.ndarray, pos: tuple[float, float, float], vel: tuple[float, float, float]) -> int:
        """Create the tested grain in place (a clump moved after creation leaves its members behind)."""
        self.grain = self.m.add_grain(pos, tuple(q), vel=vel)
        # Sorted ids: appendClumped appends the members in template order.
        self.members = sorted(O.bodies[self.grain].shape.members.keys())
        for k in self.members:
            O.bodies[k].mask = GRAIN_MASK
        return self.grain

    def engines(self, extra: list) -> list:
        """The study's engines (with its quinoa-PLA rolling fix), the collider told to skip
        bed-bed pairs, then ``extra``."""
        engines = self.m.engines(extra, fix_command="bench_fix()")
        for e in engines:
            if isinstance(e, InsertionSortCollider):
                e.avoidSelfInteractionMask = BED_MASK
        return engines

    def thickness_axis(self) -> np.ndarray:
        """Unit normal of the grain's mid-plane (its thickness axis), from the member centres.

        Taken from the members, not from ``state.ori``: a clump's frame is its principal
        frame, whose axes YADE may order differently from the template's.
        """
        c = np.array([list(O.bodies[k].state.pos) for k in self.members])
        return np.linalg.svd(c - c.mean(axis=0))[2][-1]

    def contacts(self) -> list:
        """Real interactions of the tested grain's members."""
        return [i for k in self.members for i in O.bodies[k].intrs() if i.isReal]

    def touches_backing(self) -> bool:
        """True when the grain touches the PLA backing of a glued-grain plate."""
        f = set(self.facets)
        return any(i.id1 in f or i.id2 in f for i in self.contacts())

    def kinetic_norm(self) -> float:
        """Kinetic energy of the grain / (m g L), rotation included (``O.energy`` is wrong for clumps)."""
        st = O.bodies[self.grain].state
        w = st.ori.conjugate() * st.angVel  # body frame: the inertia is diagonal there
        ke = 0.5 * st.mass * st.vel.squaredNorm() + 0.5 * sum(st.inertia[k] * w[k] ** 2 for k in range(3))
        return ke / (st.mass * Q.GRAVITY * self.m.p["grain_length"])

    def fix(self) -> None:
        """The study's rolling pass (``Model.fix_rolling``): every contact's cap, PLA facets known."""
        self.m.fix_rolling(frozenset(self.facets))


def newton() -> NewtonIntegrator:
    """The scene's integrator (looked up again after a snapshot is loaded)."""
    return [e for e in O.engines if isinstance(e, NewtonIntegrator)][0]


def quat_np(q: Quaternion) -> np.ndarray:
    """A yade Quaternion as a (w, x, y, z) array."""
    return np.array([q[3], q[0], q[1], q[2]])  # yade's Quaternion indexes x, y, z, w


def rotation_in_plane(q0: Quaternion, q1: Quaternion) -> float:
    """Rotation angle [rad] from ``q0`` to ``q1`` about axes in the plate (spin about z excluded)."""
    rel = quat_np(q1 * q0.conjugate())
    if rel[0] < 0:
        rel = -rel
    angle = 2.0 * math.atan2(float(np.linalg.norm(rel[1:])), float(rel[0]))
    axis = rel[1:] / max(float(np.linalg.norm(rel[1:])), 1e-300)
    return angle * math.hypot(axis[0], axis[1])


# -- tilt tests -----------------------------------------------------------------------------
class Tilt:
    """One repeat of the inclined-plane test: place, settle, tilt, detect the onset.

    Stages run from a PyRunner calling :meth:`check` (commands live in ``__main__``).

    Onset is a runaway, not a creep: a *motion* is under way once the grain's
    speed exceeds ``START_SPEED * L * omega`` (omega the tilt rate: quasi-static
    creep moves at speeds proportional to it, settling jitter oscillates through
    zero); it started at the last check slower than ``REST_SPEED * L * omega``
    and ends when the speed falls that low again.  It is the onset once it has
    carried the centre of mass ``ONSET_CONFIRM * L`` from where it started; the
    onset angle is the plate angle at its start.
    """

    def __init__(self, m: Q.Model, pair: str, q: np.ndarray, rng: np.random.Generator, proto: Protocol) -> None:
        O.dt = m.dt
        self.m, self.L = m, m.p["grain_length"]
        self.rate, self.max_tilt = math.radians(proto.rate_deg_s), math.radians(proto.max_tilt_deg)
        self.scene = Scene(m, pair, rng, proto.bed_spacing)
        # On the glued plate the grain lands somewhere on the bed pattern, not always on one spot.
        xy = tuple(rng.uniform(-0.5 * self.L, 0.5 * self.L, 2)) if pair == "qq" else (0.0, 0.0)
        z = self.scene.contact_height(q, xy) + PLACE_GAP * self.L
        self.scene.add_grain(q, (xy[0], xy[1], z), (0.0, 0.0, 0.0))
        if proto.planar:
            # Translation along y and rotations about x and z blocked: an edge-on grain can only roll
            # about y, in its ring's plane, so it cannot fall over sideways (a coin on its rim is unstable
            # without a rolling cap: its centre is above its members' centres).
            O.bodies[self.scene.grain].state.blockedDOFs = "yXZ"
        n_check = max(1, round(CHECK_S / O.dt))
        O.engines = self.scene.engines([PyRunner(iterPeriod=n_check, command="bench_check()")])
        MAIN["bench_fix"] = self.scene.fix
        MAIN["bench_check"] = self.check
        self.stage = "settle"
        self.quiet_since: float | None = None

    def check(self) -> None:
        """The PyRunner's entry: one check of the current stage."""
        if self.stage == "settle":
            self._settle()
        else:
            self._tilt()

    def _settle(self) -> None:
        ke = self.scene.kinetic_norm()
        quiet = ke < REST_KE and bool(self.scene.contacts())
        if quiet and self.quiet_since is None:
            self.quiet_since = O.time
        elif not quiet:
            self.quiet_since = None
        at_rest = self.quiet_since is not None and O.time - self.quiet_since >= REST_WINDOW_S
        if at_rest or O.time >= SETTLE_MAX_S:
            st = O.bodies[self.scene.grain].state
            touching = self.scene.contacts()
            cps = np.array([list(i.geom.contactPoint) for i in touching]).reshape(-1, 3)
            index = {b: k for k, b in enumerate(self.scene.members)}
            down = touching[int(np.argmax(cps[:, 0]))] if touching else None
            tilt = math.degrees(math.acos(min(1.0, abs(float(self.scene.thickness_axis()[2])))))
            self.rest = {"settled": at_rest, "settle_time_s": O.time, "rest_ke_norm": ke,
                         "rest_tilt_deg": tilt, "rest_pose": rest_pose(tilt), "rest_contacts": len(cps),
                         # Arm of a roll: the centre of mass above its contacts (the plate normal is z).
                         "rest_height_m": st.pos[2] - (float(cps[:, 2].mean()) if len(cps) else 0.0),
                         # Base the grain must tip over: extent of its contacts along the slope (x).
                         "rest_span_x_m": float(np.ptp(cps[:, 0])) if len(cps) else 0.0,
                         # The member the grain must tip over: its contact is the farthest downhill (+x).
                         "rest_arm_down_m": float(cps[:, 0].max() - st.pos[0]) if len(cps) else 0.0,
                         # Template indices of the members in contact (member k at 360 k/n deg) ...
                         "rest_members": sorted({index[i.id1] if i.id1 in index else index[i.id2]
                                                 for i in touching}),
                         # ... and of the one farthest downhill.
                         "rest_member_down": (index[down.id1] if down.id1 in index else index[down.id2])
                         if touching else None}
            self.rest_pos = Vector3(st.pos)
            self.backing = self.scene.touches_backing()
            O.pause()

    def _begin_tilt(self, stage: str, beta0: float, rate: float) -> None:
        self.stage, self.beta0, self.t0, self.w = stage, beta0, O.time, rate
        self.v_start, self.v_rest = START_SPEED * self.L * rate, REST_SPEED * self.L * rate
        self.motion: tuple[float, Vector3, Quaternion] | None = None  # (angle, position, orientation) at its start
        self.last_slow = self._pose()
        self.next_snapshot = beta0 + math.radians(SNAPSHOT_DEG)
        self.result: dict = {"onset": False}

    def _pose(self) -> tuple[float, Vector3, Quaternion]:
        st = O.bodies[self.scene.grain].state
        return self.beta0 + self.w * (O.time - self.t0), Vector3(st.pos), Quaternion(st.ori)

    def _tilt(self) -> None:
        beta, pos, ori = pose = self._pose()
        newton().gravity = Vector3(Q.GRAVITY * math.sin(beta), 0.0, -Q.GRAVITY * math.cos(beta))
        self.backing = self.backing or self.scene.touches_backing()
        if self.stage == "pilot" and beta >= self.next_snapshot:
            self.snapshots.append((beta, f"b{len(self.snapshots)}"))
            O.saveTmp(self.snapshots[-1][1])
            self.next_snapshot += math.radians(SNAPSHOT_DEG)
        speed = O.bodies[self.scene.grain].state.vel.norm()
        if speed <= self.v_rest:
            self.last_slow, self.motion = pose, None
        elif speed > self.v_start and self.motion is None:
            self.motion = self.last_slow
        if self.motion is not None and (pos - self.motion[1]).norm() > ONSET_CONFIRM * self.L:
            beta_start, pos0, ori0 = self.motion
            d = (pos - pos0).norm()
            theta = rotation_in_plane(ori0, ori)
            self.result = {"onset": True, "beta_start": beta_start, "beta_confirm": beta,
                           "roll_ratio": theta * self.rest["rest_height_m"] / d,
                           "rotation_deg": math.degrees(theta),
                           "creep_before_onset_m": (pos0 - self.rest_pos).norm()}
            O.pause()
        elif beta >= self.max_tilt:
            O.pause()

    def run(self) -> dict:
        """Settle, pilot tilt, slow tilt from the pilot's snapshot; the repeat's record."""
        O.run(-1, True)  # settle (pauses itself)
        self.snapshots: list[tuple[float, str]] = [(0.0, "b_rest")]
        O.saveTmp("b_rest")
        self._begin_tilt("pilot", 0.0, PILOT_FACTOR * self.rate)
        O.run(-1, True)
        pilot = self.result
        out = dict(self.rest, pilot_onset_deg=math.degrees(pilot["beta_start"]) if pilot["onset"] else None)
        if pilot["onset"]:
            limit = max(pilot["beta_start"] - math.radians(MARGIN_DEG), 0.0)
            beta0, name = max((s for s in self.snapshots if s[0] <= limit), key=lambda s: s[0])
            O.loadTmp(name)
            self._begin_tilt("slow", beta0, self.rate)
            O.run(-1, True)
            out["slow_start_deg"] = math.degrees(beta0)
        res = self.result
        if res["onset"]:
            out.update(onset_deg=math.degrees(res["beta_start"]), tan_onset=math.tan(res["beta_start"]),
                       confirm_deg=math.degrees(res["beta_confirm"]), roll_ratio=res["roll_ratio"],
                       rotation_deg=res["rotation_deg"], motion=motion_kind(res["roll_ratio"]),
                       creep_before_onset_m=res["creep_before_onset_m"])
        else:
            out.update(onset_deg=None, tan_onset=None, motion="none")
        # Only a glued-grain plate has a backing the grain should not reach.
        out["touched_backing"] = bool(self.backing) if self.scene.bed_ids else None
        out["simulated_time_s"] = O.time
        return out


def rest_pose(tilt_deg: float) -> str:
    """``flat`` (on its face), ``edge`` (on its rim) or ``leaning`` from the thickness axis' tilt."""
    return "flat" if tilt_deg < FLAT_DEG else "edge" if tilt_deg > EDGE_DEG else "leaning"


def motion_kind(ratio: float) -> str:
    """``slide``, ``roll`` (roll or tip) or ``mixed`` from rotation x arm / displacement."""
    return "slide" if ratio < ROLL_RATIO[0] else "roll" if ratio > ROLL_RATIO[1] else "mixed"


# -- drop test -------------------------------------------------------------------------------
class Drop:
    """One repeat of the drop test: fall H, bounce, rebound apex of the centre of mass."""

    def __init__(self, m: Q.Model, pair: str, q: np.ndarray, rng: np.random.Generator, proto: Protocol) -> None:
        O.dt = m.dt
        self.m = m
        self.H = height = proto.height_m
        self.scene = Scene(m, pair, rng, proto.bed_spacing)
        xy = tuple(rng.uniform(-0.5, 0.5, 2) * m.p["grain_length"]) if pair == "qq" else (0.0, 0.0)
        self.z_contact_planned = self.scene.contact_height(q, xy)
        gap = DROP_GAP * m.p["grain_length"]
        # Free fall is ballistic: start just above the contact with the speed gained over H - gap.
        v = -math.sqrt(2.0 * Q.GRAVITY * (height - gap))
        self.scene.add_grain(q, (xy[0], xy[1], self.z_contact_planned + gap), (0.0, 0.0, v))
        O.engines = self.scene.engines([PyRunner(iterPeriod=1, command="bench_watch()")])
        MAIN["bench_fix"] = self.scene.fix
        MAIN["bench_watch"] = self.watch
        self.rec: dict = {"v_in": None, "z_contact": None, "t_contact": None, "v_out": None,
                          "rot_fraction": None, "apex": None, "airborne_at_apex": None}
        self.v_prev = v
        self.rising = False
        self.backing = False
        self.t_limit = 2.0 * math.sqrt(2.0 * height / Q.GRAVITY)

    def watch(self) -> None:
        """The PyRunner's entry, every step: first contact, separation, apex."""
        st = O.bodies[self.scene.grain].state
        rec = self.rec
        touching = bool(self.scene.contacts())
        self.backing = self.backing or (touching and self.scene.touches_backing())
        if rec["t_contact"] is None:
            if touching:
                rec.update(t_contact=O.time, z_contact=st.pos[2], v_in=-self.v_prev)
            self.v_prev = st.vel[2]
            return
        if not touching and rec["v_out"] is None:
            ke = self.scene.kinetic_norm() * st.mass * Q.GRAVITY * self.m.p["grain_length"]
            trans = 0.5 * st.mass * st.vel.squaredNorm()
            rec.update(v_out=[st.vel[0], st.vel[1], st.vel[2]], rot_fraction=(ke - trans) / ke if ke > 0 else 0.0)
        if st.vel[2] > 0:
            self.rising = True
        elif self.rising:
            rec.update(apex=st.pos[2], airborne_at_apex=not touching)
            O.pause()
        if O.time - rec["t_contact"] > self.t_limit:
            O.pause()  # never rose again within the flight time of a perfect bounce

    def run(self) -> dict:
        """Fall, bounce, rise to the apex; the repeat's record."""
        O.run(int(1.0 / O.dt), True)  # pauses itself at the apex
        rec = self.rec
        h = max(0.0, rec["apex"] - rec["z_contact"]) if rec["apex"] is not None else 0.0
        vo = rec["v_out"]
        horiz = math.hypot(vo[0], vo[1]) / vo[2] if vo is not None and vo[2] > 0 else None
        return {"H_m": self.H, "h_m": h, "e": math.sqrt(h / self.H),
                "e_velocity": vo[2] / rec["v_in"] if vo is not None else None,
                "rebound_horizontal_over_vertical": horiz,
                "direct": horiz is not None and horiz < DIRECT_RATIO,
                "rotational_energy_fraction_after": rec["rot_fraction"],
                "airborne_at_apex": rec["airborne_at_apex"],
                "touched_backing": self.backing if self.scene.bed_ids else None,
                "simulated_time_s": O.time}


# -- the test and its report -------------------------------------------------------------------
def stats(values: list[float]) -> dict:
    """Mean, sample standard deviation, count and the values themselves."""
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()) if a.size else None, "sd": float(a.std(ddof=1)) if a.size > 1 else None,
            "n": int(a.size), "values": [float(v) for v in a]}


def run_test(test: str, pair: str, p: dict, repeats: int, proto: Protocol) -> dict:
    """Run ``repeats`` repeats of one bench test and report it the lab's way.

    Parameters
    ----------
    test : {"sliding", "rolling", "drop"}
    pair : {"qq", "qp"}
    p : dict
        Resolved parameter set (``load_inputs``); its ``seed`` seeds the repeats.
    repeats : int
    proto : Protocol

    Returns
    -------
    dict
        Input coefficient, the model's coefficient measured the lab's way
        (``model``: mean, sd, n, values), the paper's measurement, protocol,
        per-repeat ``detail`` and run information.

    Repeat ``i`` draws its orientation (and plate layout) from child ``i`` of
    ``SeedSequence(seed)``: the same repeat whatever ``repeats`` is.
    """
    t_wall = time.time()
    children = np.random.SeedSequence(p["seed"]).spawn(repeats)
    spin = None if proto.rest_edge is None else edge_spin(
        Q.grain_template(p["grain_length"], p["grain_width"], p["grain_thickness"], p["grain_spheres"]),
        proto.rest_edge)
    detail = []
    for i, child in enumerate(children):
        rng = np.random.default_rng(child)
        q = orientation(proto.orientation, rng, spin)
        O.reset()
        m = Q.Model(p)  # materials of the fresh scene
        rep = (Drop if test == "drop" else Tilt)(m, pair, q, rng, proto).run()
        detail.append({"repeat": i, "quaternion_wxyz": [float(c) for c in q], **rep})
    key = INPUT_KEY[(test, pair)]
    out: dict = {"test": test, "pair": pair, "profile": p["profile"], "seed": p["seed"], "repeats": repeats,
                 "orientation": proto.orientation, "input": {"name": key, "value": p[key]},
                 "paper_measured": {"value": MEASURED[(test, pair)], "repeats": PAPER_REPEATS[(test, pair)]},
                 "rolling_arm_m": m.arm}
    if test == "drop":
        out["model"] = stats([r["e"] for r in detail])
        out["model_direct_only"] = stats([r["e"] for r in detail if r["direct"]])
        out["protocol"] = {"H_m": proto.height_m, "H": "fall of the centre of mass from release to first contact",
                           "h": "rebound apex of the centre of mass above its height at first contact",
                           "e": "sqrt(h/H)", "release": f"{proto.orientation} orientation, no spin",
                           "direct": f"horizontal/vertical speed after the bounce < {DIRECT_RATIO}"}
    else:
        want = "slide" if test == "sliding" else "roll"
        out["model"] = stats([r["tan_onset"] for r in detail if r["motion"] == want])
        out["model"]["motion"] = want
        out["model_all_onsets"] = stats([r["tan_onset"] for r in detail if r["tan_onset"] is not None])
        out["motion_counts"] = {k: sum(r["motion"] == k for r in detail)
                                for k in ("slide", "roll", "mixed", "none")}
        out["protocol"] = {"rate_deg_s": proto.rate_deg_s, "pilot_rate_deg_s": PILOT_FACTOR * proto.rate_deg_s,
                           "max_tilt_deg": proto.max_tilt_deg, "place_gap_L": PLACE_GAP,
                           "onset": f"a motion (centre faster than {START_SPEED} L x tilt rate) that carries the "
                                    f"centre {ONSET_CONFIRM} L; angle at its start (last check slower than "
                                    f"{REST_SPEED} L x tilt rate)",
                           "coefficient": "tan(onset angle)",
                           "roll_ratio": "in-plane rotation x rest height / displacement",
                           "motion": f"slide < {ROLL_RATIO[0]} <= mixed <= {ROLL_RATIO[1]} < roll"}
    if pair == "qq":
        out["protocol"]["bed_spacing_L"] = proto.bed_spacing
    out["options"] = asdict(proto)
    out.update(detail=detail, params=p, time_step_s=m.dt, rayleigh_time_step_s=m.dt_rayleigh,
               wall_time_s=time.time() - t_wall, yade_version=Q.YADE_VERSION)
    return out


def check_protocol(proto: Protocol, repeats: int, p: dict) -> None:
    """Raise ``params.ParamError`` for options no test can run with."""
    if repeats < 1:
        raise P.ParamError(f"--repeats = {repeats} must be at least 1")
    if not proto.height_m > DROP_GAP * p["grain_length"]:
        raise P.ParamError(f"--height = {proto.height_m} m must exceed {DROP_GAP} grain lengths")
    if not proto.rate_deg_s > 0:
        raise P.ParamError(f"--rate-deg-s = {proto.rate_deg_s} must be > 0")
    if not 0 < proto.max_tilt_deg < 90:
        raise P.ParamError(f"--max-tilt-deg = {proto.max_tilt_deg} must be in (0, 90)")
    if proto.rest_edge is not None and (proto.orientation != "edge"
                                        or not 0 <= proto.rest_edge < p["grain_spheres"]):
        raise P.ParamError(f"--rest-edge = {proto.rest_edge} needs --orientation edge and a member index in "
                           f"[0, {p['grain_spheres'] - 1}] (grain_spheres = {p['grain_spheres']})")
    if not proto.bed_spacing >= 1.0:
        raise P.ParamError(f"--bed-spacing = {proto.bed_spacing} must be >= 1 (glued grains may not overlap)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Protocol choices and measured results: yade_scripts/BENCH_TESTS.md")
    sub = ap.add_subparsers(dest="test", required=True)
    for name, help_, orient in (("sliding", "inclined plane, onset of sliding: mu_s = tan(beta)", "random"),
                                ("rolling", "inclined plane, onset of rolling: mu_r = tan(beta)", "edge"),
                                ("drop", "drop test: e = sqrt(h/H)", "random")):
        s = sub.add_parser(name, help=help_, description=help_)
        s.add_argument("--pair", choices=["qq", "qp"], required=True,
                       help="qq: onto glued quinoa grains; qp: onto PLA")
        s.add_argument("--repeats", type=int, default=5, help="repeats (random orientations) [default 5]")
        s.add_argument("--seed", type=int, default=None, help="seed of the orientations [default: params' seed]")
        s.add_argument("--params", type=Path, default=None,
                       help="parameter file as for repose.py [default: the measured coefficients]")
        s.add_argument("--profile", default=None, choices=sorted(P.PROFILES),
                       help="moduli, density, size, time step [default: the file's, else paper]")
        s.add_argument("--orientation", choices=["random", "flat", "edge", "pointdown"], default=orient,
                       help=f"release orientation [default {orient}]")
        if name != "drop":
            s.add_argument("--planar", action="store_true",
                           help="the grain moves in the x-z plane only (no fall sideways): with "
                                "--orientation edge, a roll about the thickness axis alone")
            s.add_argument("--rest-edge", type=int, default=None, metavar="K",
                           help="with --orientation edge: release the grain level on the edge of members K "
                                "and K+1 (member k at 360 k/n deg; K+1 downhill) instead of a random spin")
        s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="set any parameter last, e.g. grain_spheres=12 (repeatable)")
        s.add_argument("--bed-spacing", type=float, default=BED_SPACING,
                       help=f"qq: lattice spacing of the glued grains [grain lengths] [default {BED_SPACING}]")
        if name == "drop":
            s.add_argument("--height", type=float, default=Protocol.height_m,
                           help=f"drop height H [m] [default {Protocol.height_m}]")
        else:
            s.add_argument("--rate-deg-s", type=float, default=Protocol.rate_deg_s,
                           help=f"slow tilt rate [deg/s] [default {Protocol.rate_deg_s}]")
            s.add_argument("--max-tilt-deg", type=float, default=Protocol.max_tilt_deg,
                           help=f"'no onset' beyond [default {Protocol.max_tilt_deg}]")
    a = ap.parse_args(argv)
    try:
        p = load_inputs(a.params, a.profile, a.seed, parse_set(a.set))
        proto = Protocol(orientation=a.orientation, bed_spacing=a.bed_spacing,
                         **({"height_m": a.height} if a.test == "drop" else
                            {"rate_deg_s": a.rate_deg_s, "max_tilt_deg": a.max_tilt_deg,
                             "planar": a.planar, "rest_edge": a.rest_edge}))
        check_protocol(proto, a.repeats, p)
    except P.ParamError as exc:
        print(f"bad input: {exc}", file=sys.stderr)
        return 2
    res = run_test(a.test, a.pair, p, a.repeats, proto)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    from runfiles import exit_now

    exit_now(main())
