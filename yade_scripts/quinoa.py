"""The quinoa DEM model shared by every YADE script: grain, materials, contact law.

Runs under Debian's python3 (module form of yade, which opens no network port)
or inside ``yade -n -x``.  Imports only yade, numpy and the standard library.

Traps of YADE 2023.02a handled here (see shared/YADE_NOTES.md):
- clump members carry the clump's mass, so Mindlin damping gives the input
  restitution (otherwise clumps bounce with e = 0.60-0.74 for an input 0.5);
- Mindlin's rolling moment resists the grains' relative rotation (EDEM's, each grain's
  own), is one value per functor and holds no cap at zero normal force: the study
  (``rolling_model`` 2) turns it off and :meth:`Model.fix_rolling`, run right after the
  interaction loop, applies EDEM's torque; for the earlier spring (0, 1) it gives each
  quinoa-PLA contact its own cap and zeroes every moment whose normal force is 0;
- the time step is computed from the Rayleigh formula, not from the empty scene;
- ``NewtonIntegrator.damping = 0`` (EDEM-like: no numerical damping).
"""
from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one process per core is faster for sweeps
if "yade" not in sys.modules:
    sys.path.insert(0, "/usr/lib/x86_64-linux-gnu/yade-double/py")

import numpy as np  # noqa: E402
import yade  # noqa: E402
from yade import utils  # noqa: E402
from yade.wrapper import (  # noqa: E402
    ForceResetter, FrictMat, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Facet_Aabb,
    InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ig2_Facet_Sphere_ScGeom,
    Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin, NewtonIntegrator,
    MatchMaker, Omega, PyRunner,
)

O = Omega()
GRAVITY = 9.81
YADE_VERSION = str(getattr(yade.config, "version", "unknown"))
# Discretisation used for clump mass/inertia: overlaps counted once to < 1 % (YADE_NOTES).
CLUMP_DISCRETIZATION = 20
# rolling_model 2: passes a contact keeps its arm (20 steps at rolling_fix_period 2; docs/model.md "Rolling").
ARM_REFRESH = 10


def grain_template(length: float, width: float, thickness: float,
                   n: int = 6) -> list[tuple[tuple[float, float, float], float]]:
    """``n`` equal spheres on an ellipse in the grain's mid-plane (the paper's model: n = 6).

    The spheres' radius is half the thickness; their centres lie at angles
    0, 360/n, ..., 360 (n - 1)/n degrees on an ellipse whose semi-axes make the
    clump's extents exactly ``length`` (x), ``width`` (y) and ``thickness`` (z):
    a = length/2 - r, and b = (width/2 - r) / max_k |sin(360 k/n)|, the largest
    |sin| being that of the angle 360 (n//4)/n (60 degrees for n = 6, 90 for n a
    multiple of 4).  ``n`` must be even (an odd ring reaches only one end of its
    long axis) and at least 6.

    Returns
    -------
    list of ((x, y, z), radius)
        Member centres in the grain frame [m] and radii [m].
    """
    if n < 6 or n % 2:
        raise ValueError(f"a grain needs an even number of spheres >= 6, not {n}")
    r = thickness / 2.0
    a = length / 2.0 - r
    b = (width / 2.0 - r) / math.sin(math.radians(360.0 * (n // 4) / n))
    if a < 0 or b < 0:
        raise ValueError("grain length and width must exceed its thickness")
    return [((a * math.cos(t), b * math.sin(t), 0.0), r)
            for t in np.radians(np.arange(n) * 360.0 / n)]


def template_extents(template: list[tuple[tuple[float, float, float], float]]) -> tuple[float, float, float]:
    """Clump extents along x, y, z [m] (checked against the measured grain size)."""
    c = np.array([m[0] for m in template])
    r = np.array([m[1] for m in template])
    return tuple(float(v) for v in (c + r[:, None]).max(axis=0) - (c - r[:, None]).min(axis=0))


def _template_grid(template: list[tuple[tuple[float, float, float], float]], n: int):
    """Centres of a regular ``n``^3 grid over the clump's bounding box, which of them lie
    inside a member sphere, and the box's corners."""
    c = np.array([m[0] for m in template])
    r = np.array([m[1] for m in template])
    lo, hi = (c - r[:, None]).min(axis=0), (c + r[:, None]).max(axis=0)
    axes = [lo[k] + (np.arange(n) + 0.5) * (hi[k] - lo[k]) / n for k in range(3)]
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
    inside = np.zeros(len(pts), dtype=bool)
    for ci, ri in zip(c, r):
        inside |= ((pts - ci) ** 2).sum(axis=1) <= ri * ri
    return pts, inside, lo, hi


def template_volume(template: list[tuple[tuple[float, float, float], float]], n: int = 80) -> float:
    """Volume of the union of the member spheres [m^3], overlaps counted once.

    Counted on a regular ``n``^3 grid over the bounding box (deterministic;
    relative error below 0.5 % at n = 80).
    """
    _, inside, lo, hi = _template_grid(template, n)
    return float(inside.mean() * np.prod(hi - lo))


def template_inertia_min(template: list[tuple[tuple[float, float, float], float]], density: float,
                         n: int = 80) -> float:
    """Smallest principal moment of inertia of the clump about its centre of mass [kg m^2].

    Integrated on the same regular ``n``^3 grid as :func:`template_volume` (overlaps
    counted once; within 1 % of YADE's discretised clump inertia).
    """
    pts, inside, lo, hi = _template_grid(template, n)
    q = pts[inside] - pts[inside].mean(axis=0)
    dm = density * float(np.prod(hi - lo)) / n ** 3
    tensor = dm * ((q ** 2).sum() * np.eye(3) - q.T @ q)
    return float(np.linalg.eigvalsh(tensor).min())


def rolling_stiffness(stability: float, inertia: float, dt: float) -> float:
    """k_r = s^2 I / (2 dt^2) [N m/rad]: a spring between two free grains has omega dt = s.

    Mindlin's rolling spring is uncapped in the steps where the law has set the normal
    force of a separating damped contact to 0; there it is a free spring between two
    grains of inertia ``I`` (relative mode omega^2 = 2 k_r / I), which the leapfrog
    integrator keeps bounded only for omega dt well below 2.
    """
    return stability ** 2 * inertia / (2.0 * dt * dt)


def rayleigh_time_step(radius: float, density: float, young: float, poisson: float) -> float:
    """Rayleigh time step T_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766) [s]."""
    shear = young / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """Hertz E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2) [Pa], as in YADE's Ip2 and EDEM."""
    return 1.0 / ((1.0 - nu1 ** 2) / e1 + (1.0 - nu2 ** 2) / e2)


def rolling_arm(template: list[tuple[tuple[float, float, float], float]], n: int = 4000) -> float:
    """Mean distance from the clump's centre of mass to a point of its outer surface [m].

    EDEM's standard rolling friction uses R_i, the distance from the contact point to
    the particle's centre of mass.  Per contact that would need a Python pass over every
    contact at every step; the model uses its mean over the clump's outer surface (the
    member spheres' surface outside the other members, area-weighted), a constant of the
    grain's shape.  ``n`` points per member on a Fibonacci lattice (deterministic).
    """
    c = np.array([m[0] for m in template])
    r = np.array([m[1] for m in template])
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (1.0 + 5.0 ** 0.5) * k
    unit = np.column_stack([np.sqrt(1.0 - z * z) * np.cos(phi), np.sqrt(1.0 - z * z) * np.sin(phi), z])
    com = c.mean(axis=0)  # equal members on a symmetric ring: the centroid is the centre of mass
    dist, weight = [], []
    for ci, ri in zip(c, r):
        pts = ci + ri * unit
        outside = np.all(((pts[:, None, :] - c[None, :, :]) ** 2).sum(axis=2) >= r[None, :] ** 2 * (1 - 1e-9), axis=1)
        dist.append(np.linalg.norm(pts[outside] - com, axis=1))
        weight.append(np.full(outside.sum(), ri * ri))  # area per point ~ r^2 / n
    return float(np.average(np.concatenate(dist), weights=np.concatenate(weight)))


class Model:
    """Materials, contact engines and grain factory for one parameter set ``p``.

    Parameters
    ----------
    p : dict
        A resolved parameter set (``params.resolve``): SI units.
    existing : bool
        Use the materials of a loaded scene (checkpoint) instead of appending new ones.
    """

    def __init__(self, p: dict, existing: bool = False) -> None:
        self.p = p
        self.template = grain_template(p["grain_length"], p["grain_width"], p["grain_thickness"],
                                       p["grain_spheres"])
        self.r_member = min(m[1] for m in self.template)
        self.bounding_radius = p["grain_length"] / 2.0
        self.dt_rayleigh = rayleigh_time_step(self.r_member, p["density_quinoa"], p["young_quinoa"],
                                              p["poisson_quinoa"])
        self.dt = p["timestep_fraction"] * self.dt_rayleigh
        self.grain_volume = template_volume(self.template)
        self.grain_mass = self.grain_volume * p["density_quinoa"]
        # Rolling resistance (docs/model.md "Rolling"): the study's is EDEM's constant torque
        # (rolling_model 2, _rolling_own_rotation: no spring, k_r unused).  The earlier models (0, 1)
        # use one elastic-plastic spring per contact, as stiff as the time step allows (k_r from
        # the clump's inertia and dt, not from the moduli), capped at mu_r R_arm |F_n| with EDEM's
        # arm averaged over the grain's surface.
        self.inertia_min = template_inertia_min(self.template, p["density_quinoa"])
        self.kr = rolling_stiffness(p["rolling_stability"], self.inertia_min, self.dt)
        self.arm = rolling_arm(self.template)
        self.cap_qq = p["mu_r_qq"] * self.arm
        self.cap_qp = p["mu_r_qp"] * self.arm
        self._grain_of: dict[int, int] = {}  # rolling_model 1, 2: member id -> its grain's id (_grain)
        self._arms: dict[tuple[int, int], tuple] = {}  # rolling_model 2: contact -> levers, kept ARM_REFRESH passes
        self._passes = 0
        if existing:
            labels = [m.label for m in O.materials]
            self.quinoa, self.pla = labels.index("quinoa"), labels.index("pla")
        else:
            self.quinoa = O.materials.append(FrictMat(
                label="quinoa", young=p["young_quinoa"], poisson=p["poisson_quinoa"],
                density=p["density_quinoa"], frictionAngle=math.atan(p["mu_s_qq"])))
            self.pla = O.materials.append(FrictMat(
                label="pla", young=p["young_pla"], poisson=p["poisson_pla"],
                density=p["density_pla"], frictionAngle=math.atan(p["mu_s_qp"])))

    # -- contact law -----------------------------------------------------------------
    def per_pair(self, qq: float, qp: float) -> MatchMaker:
        """A MatchMaker giving ``qq`` to quinoa-quinoa and ``qp`` to quinoa-PLA pairs."""
        q, s = self.quinoa, self.pla
        return MatchMaker(matches=((q, q, qq), (q, s, qp), (s, s, qp)))

    def engines(self, extra: list | None = None, fix_command: str | None = None) -> list:
        """ForceResetter, collider, Hertz-Mindlin interaction loop, Newton; then ``extra``.

        ``fix_command`` (a PyRunner command calling :meth:`fix_rolling`) runs right
        after the interaction loop, every ``rolling_fix_period`` steps, before the
        integrator moves the grains with the torques it sets.
        """
        p = self.p
        # Ip2's cap is eta * Rmean, Rmean = r for two equal members.  mu_r = 0 means no rolling
        # moment: k_r = 0.  (A cap of 0 is no cap in YADE's Mindlin law -- `if (MomentMax > 0)` --
        # so a spring with k_r > 0 would stay elastic, uncapped.)
        ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
            en=self.per_pair(p["restitution_qq"], p["restitution_qp"]),
            es=self.per_pair(p["restitution_qq"], p["restitution_qp"]),
            frictAngle=self.per_pair(math.atan(p["mu_s_qq"]), math.atan(p["mu_s_qp"])),
            krot=self.kr if self.cap_qq > 0 and p["rolling_model"] != 2 else 0.0,
            eta=self.cap_qq / self.r_member, ktwist=0.0)
        # initRun: a PyRunner skips its first step otherwise, and a contact made in it (a scene
        # built in contact) would miss its rolling torque, or its quinoa-PLA cap.
        fix = [PyRunner(iterPeriod=p["rolling_fix_period"], command=fix_command, label="rolling_fix",
                        initRun=True)] if fix_command else []
        return [
            ForceResetter(),
            # targetInterv=-1: every body's box grows by the full verletDist.  YADE's
            # default (100) shrinks the boxes of slow grains, and in a heap hit by a
            # stream some grain always outruns its box: the collider then ran at every
            # step (docs/speed.md "Savings that change no physics": x 1.37 a step on a growing heap).
            InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()],
                                  verletDist=0.1 * self.r_member, targetInterv=-1),
            InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()], [ip2],
                            [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=p["rolling_model"] != 2)]),
        ] + fix + [
            NewtonIntegrator(gravity=(0.0, 0.0, -GRAVITY), damping=0.0, label="newton"),
        ] + list(extra or [])

    def fix_rolling(self, facet_ids: frozenset) -> int:
        """The rolling pass: EDEM's torque (``rolling_model`` 2), or the spring's caps held (0, 1).

        ``facet_ids`` are the ids of the PLA facets (a frozenset, made once per scene).
        Run after the interaction loop, every ``rolling_fix_period`` steps.  Model 2 (the
        study's): :meth:`_rolling_own_rotation`.  Model 1: :meth:`_rolling_contact_arm`.
        For model 0 (every step), three defects of YADE 2023.02a's Mindlin law are corrected here:

        - no cap at zero normal force, on every contact: in the last steps of a damped
          separation Mindlin sets the normal force to 0 (no attraction) and then skips the
          cap (``if (MomentMax > 0)``), so the stiff rolling spring acts without limit
          (a grain-on-grain impact lost up to 11 times the spin a constant torque allows);
          EDEM's torque is 0 there, so the moment is set to 0;
        - one ``eta`` per functor: a new quinoa-PLA contact starts with the quinoa-quinoa
          cap (times 1.5: ``Ig2_Facet_Sphere_ScGeom`` counts the facet as a sphere of
          radius 2 r); it gets ``mu_r_qp R_arm`` and the study's ``k_r``;
        - in that first step the law has already cut the moment at the wrong cap: it is
          recomputed from this step's relative rotation (the spring starts at 0) and capped
          at ``mu_r_qp R_arm |F_n|``, which it can now reach.

        Where a moment changes, the torque the law applied this step is corrected by the
        difference (Mindlin applies -M to id1 and +M to id2).  Clump members carry the
        torques; the integrator sums them onto their clump.

        Returns
        -------
        int
            Number of moments changed in this call.
        """
        variant = self.p["rolling_model"]
        if variant == 1:
            return self._rolling_contact_arm(facet_ids)
        if variant == 2:
            return self._rolling_own_rotation(facet_ids)
        cap = self.cap_qp
        kr = self.kr if cap > 0 else 0.0
        forces, it, dt = O.forces, O.iter, O.dt
        # A contact missed in its first step (a pass every k > 1 steps) is given its cap later.
        every_step = self.p["rolling_fix_period"] == 1
        zero = yade.Vector3(0.0, 0.0, 0.0)
        n = 0
        # This runs every step over every real contact (iterating O.interactions yields real
        # ones only), so the common case is tested first and with the fewest reads: a loaded
        # contact past its first step was capped by the law itself (a quinoa-PLA one carries
        # its own cap since its first step).
        for i in O.interactions:
            ph = i.phys
            if ph.normalForce.squaredNorm() > 0.0:
                if every_step and i.iterMadeReal != it:
                    continue
                id1, id2 = i.id1, i.id2
                # Ip2 gives k_r = 0 exactly when cap_qq = 0, and then maxBendPl = 0: a PLA contact
                # whose maxBendPl equals cap already has the right k_r (no read of it needed).
                if ph.maxBendPl == cap or not (id1 in facet_ids or id2 in facet_ids):
                    continue  # a quinoa-quinoa contact, or a PLA one with its cap
                ph.maxBendPl, ph.kr = cap, kr
                old = yade.Vector3(ph.momentBend)  # a copy: the attribute is a view of the phys
                limit = cap * ph.normalForce.norm()
                if i.iterMadeReal == it:  # its first step: the spring started at 0 this step
                    new = _first_step_moment(i, kr, dt)
                else:
                    new = old
                size = new.norm()
                if size > limit:
                    new = new * (limit / size)
            else:
                # Zero normal force (the law skipped its cap): EDEM's torque is 0, on any pair.
                id1, id2 = i.id1, i.id2
                if ph.maxBendPl != cap and (id1 in facet_ids or id2 in facet_ids):
                    ph.maxBendPl, ph.kr = cap, kr
                old = yade.Vector3(ph.momentBend)
                if old.squaredNorm() == 0.0:
                    continue
                new = zero
            ph.momentBend = new
            forces.addT(id1, old - new)
            forces.addT(id2, new - old)
            n += 1
        return n

    # -- rolling variants measured against the study's model (docs/model.md "Rolling") ----------
    def _grain(self, body_id: int) -> int:
        """The id of the body that turns with member ``body_id``: its clump, or a lone sphere itself (cached)."""
        g = self._grain_of.get(body_id)
        if g is None:
            b = O.bodies[body_id]
            g = self._grain_of[body_id] = b.clumpId if b.clumpId >= 0 else body_id
        return g

    def _arm(self, body_id: int, point) -> float:
        """Distance [m] from a contact point to the centre of mass of the grain holding ``body_id``."""
        return (point - O.bodies[self._grain(body_id)].state.pos).norm()

    def _rolling_contact_arm(self, facet_ids: frozenset) -> int:
        """``rolling_model`` 1: the study's spring, capped with each contact's own arm.

        The cap is mu_r R |F_n| with R the mean of the two grains' distances from the contact
        point to their centres of mass (the grain's only, on PLA), set for the law's next step
        and applied to this step's moment; zero-force moments are 0 as in :meth:`fix_rolling`.
        """
        mu_qq, mu_qp = self.p["mu_r_qq"], self.p["mu_r_qp"]
        kr_qp = self.kr if mu_qp > 0 else 0.0
        forces, it, dt = O.forces, O.iter, O.dt
        zero = yade.Vector3(0.0, 0.0, 0.0)
        n = 0
        for i in O.interactions:
            ph = i.phys
            id1, id2 = i.id1, i.id2
            pla = id1 in facet_ids or id2 in facet_ids
            fn = ph.normalForce.norm()
            old = yade.Vector3(ph.momentBend)
            if pla and i.iterMadeReal == it:  # the spring started at 0 this step, with Ip2's k_r
                ph.kr = kr_qp
                new = _first_step_moment(i, kr_qp, dt)
            else:
                new = yade.Vector3(old)
            if fn > 0.0:
                point = i.geom.contactPoint
                arms = [self._arm(k, point) for k in (id1, id2) if k not in facet_ids]
                cap = (mu_qp if pla else mu_qq) * sum(arms) / len(arms)
                ph.maxBendPl = cap
                limit, size = cap * fn, new.norm()
                if size > limit:
                    new = new * (limit / size)
            else:
                new = zero
            if new == old:
                continue
            ph.momentBend = new
            forces.addT(id1, old - new)
            forces.addT(id2, new - old)
            n += 1
        return n

    def _rolling_own_rotation(self, facet_ids: frozenset) -> int:
        """``rolling_model`` 2: EDEM's standard rolling friction, tau_i = -mu_r F_n R_i w_i / |w_i|.

        Mindlin's moment is off (:meth:`engines`); each grain of each loaded contact is resisted
        against its own angular velocity with its own arm R_i (contact point to its centre of
        mass).  No spring: the torque is constant from the first instant and 0 at zero normal
        force.  All of a grain's contacts act along the same -w_i, so the pass sums
        mu_r F_n R_i per grain and applies one torque to the grain (the clump itself: the
        integrator adds its members' forces and torques to the clump's own).

        Two savings, measured in docs/model.md "Rolling": run every ``rolling_fix_period`` = k
        steps, the pass applies k times the torque (the same impulse over the k steps); and a
        contact's mu_r R_i is kept for :data:`ARM_REFRESH` passes (the normal force is read
        every pass), since reading the contact point and the grain's centre costs more than
        the rest of the pass.
        """
        bodies = O.bodies
        self._passes += 1
        if self._passes >= ARM_REFRESH:
            self._passes, self._arms = 0, {}
        arms = self._arms
        resist: dict = {}
        for i in O.interactions:
            fn = i.phys.normalForce.norm()
            if fn == 0.0:
                continue
            key = (i.id1, i.id2)
            lever = arms.get(key)
            if lever is None:
                lever = arms[key] = self.levers(i, facet_ids)
            for g, a in lever:
                resist[g] = resist.get(g, 0.0) + a * fn
        forces = O.forces
        for g, size in resist.items():
            w = bodies[g].state.angVel
            speed = w.norm()
            if speed > 0.0:
                forces.addT(g, w * (-size / speed))
        return len(resist)

    def levers(self, i, facet_ids: frozenset) -> tuple:
        """``((grain, k mu_r R), ...)`` of contact ``i``: each grain it touches and its torque per newton of F_n."""
        k = self.p["rolling_fix_period"]
        id1, id2 = i.id1, i.id2
        pla = id1 in facet_ids or id2 in facet_ids
        mu = k * self.p["mu_r_qp" if pla else "mu_r_qq"]
        if mu == 0.0:
            return ()
        point = i.geom.contactPoint
        return tuple((g, mu * (point - O.bodies[g].state.pos).norm())
                     for g in (self._grain(b) for b in (id1, id2) if b not in facet_ids))

    # -- grains ------------------------------------------------------------------------
    def add_grain(self, pos: tuple[float, float, float], quat: tuple[float, float, float, float],
                  vel: tuple[float, float, float] = (0.0, 0.0, 0.0), mass_fix: bool = True) -> int:
        """Add one quinoa clump at ``pos`` [m] with orientation ``quat`` (w, x, y, z).

        Mass and inertia come from the density with overlaps counted once
        (discretised); the members then carry the clump's mass so that the
        Mindlin damping gives the input restitution.

        ``mass_fix=False`` leaves YADE's member masses (for the check that shows the trap).

        Returns
        -------
        int
            The clump's body id.
        """
        w, x, y, z = quat
        q = yade.Quaternion(w, x, y, z)
        q.normalize()
        centre = yade.Vector3(*pos)
        spheres = [utils.sphere(centre + q * yade.Vector3(*c), r, material=self.quinoa)
                   for c, r in self.template]
        cid, members = O.bodies.appendClumped(spheres, discretization=CLUMP_DISCRETIZATION)
        st = O.bodies[cid].state
        st.vel = yade.Vector3(*vel)
        if mass_fix:
            for m in members:
                O.bodies[m].state.mass = st.mass
        return cid


def _first_step_moment(i, kr: float, dt: float):
    """The rolling moment a contact's spring holds after its first step, before any cap.

    The spring starts at 0, so the law's moment is -k_r dt times the bending part of the
    relative angular velocity (``ScGeom.getRelAngVel``: w2 - w1).
    """
    rel = O.bodies[i.id2].state.angVel - O.bodies[i.id1].state.angVel
    normal = i.geom.normal
    return -kr * dt * (rel - normal.dot(rel) * normal)


def random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` uniformly random unit quaternions (w, x, y, z) (Shoemake 1992)."""
    u1, u2, u3 = rng.random((3, n))
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    return np.column_stack([b * np.cos(2 * np.pi * u3), a * np.sin(2 * np.pi * u2),
                            a * np.cos(2 * np.pi * u2), b * np.sin(2 * np.pi * u3)])


def facet(vertices: list[tuple[float, float, float]], material: int) -> int:
    """Append one fixed facet and return its id."""
    return O.bodies.append(utils.facet([yade.Vector3(*v) for v in vertices], material=material,
                                       fixed=True, wire=False))


def disc_facet(radius: float, z: float, material: int) -> int:
    """One equilateral triangle whose inscribed circle is the disc of ``radius`` at height ``z``.

    A single facet: a grain under the funnel outlet touches one facet, not a
    fan of them (a fan's centre vertex multiplied contact forces 40 times).
    """
    rc = 2.0 * radius  # circumradius of the equilateral triangle with inradius `radius`
    verts = [(rc * math.cos(t), rc * math.sin(t), z) for t in np.radians([90.0, 210.0, 330.0])]
    return facet(verts, material)


FUNNEL_SEGMENTS = 48  # the polygonal funnel's radius is within 0.2 % of the circle's
FUNNEL_RINGS = 4  # bands in height: smaller facet boxes, fewer candidate contacts (docs/speed.md "Savings that change no physics")


def funnel_cone(p: dict) -> tuple[float, float, float, float]:
    """The funnel's cone from resolved parameters: ``(r_outlet, z_outlet, r_top, z_top)`` [m].

    The outlet sits at ``outlet_height``; the wall rises at ``funnel_half_angle_deg`` from
    the axis until its radius is half the top diameter.
    """
    r_top, r_out = p["funnel_top_diameter"] / 2.0, p["outlet_diameter"] / 2.0
    z_out = p["outlet_height"]
    return r_out, z_out, r_top, z_out + (r_top - r_out) / math.tan(math.radians(p["funnel_half_angle_deg"]))


def funnel_facets(p: dict, material: int, rings: int = FUNNEL_RINGS) -> list[int]:
    """Append the funnel's wall (:func:`funnel_cone`, :data:`FUNNEL_SEGMENTS` segments) and return its ids."""
    r_out, z_out, r_top, z_top = funnel_cone(p)
    return cone_facets(r_out, z_out, r_top, z_top, FUNNEL_SEGMENTS, material, rings=rings)


def cone_facets(r_bottom: float, z_bottom: float, r_top: float, z_top: float, segments: int,
                material: int, rings: int = 1) -> list[int]:
    """Side of a truncated cone (axis z) as ``2 * segments * rings`` facets, no caps.

    ``rings`` bands in height keep each facet's bounding box small: a long facet's box
    holds much of the funnel's inside, and every grain there becomes a candidate
    contact of it (the collider's cost, not the geometry's: the surface is the same).
    """
    ids = []
    th = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    for k in range(rings):
        f0, f1 = k / rings, (k + 1) / rings
        ra, za = r_bottom + f0 * (r_top - r_bottom), z_bottom + f0 * (z_top - z_bottom)
        rb, zb = r_bottom + f1 * (r_top - r_bottom), z_bottom + f1 * (z_top - z_bottom)
        for t0, t1 in zip(th[:-1], th[1:]):
            b0 = (ra * math.cos(t0), ra * math.sin(t0), za)
            b1 = (ra * math.cos(t1), ra * math.sin(t1), za)
            u0 = (rb * math.cos(t0), rb * math.sin(t0), zb)
            u1 = (rb * math.cos(t1), rb * math.sin(t1), zb)
            ids.append(facet([b0, b1, u1], material))
            ids.append(facet([b0, u1, u0], material))
    return ids
