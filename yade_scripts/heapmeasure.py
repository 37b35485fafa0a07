"""Angle of repose of a grain heap from grain positions (numpy only, no yade).

Three readings (``READINGS`` holds each definition):

* ``angle_height_deg``: the paper's Eq. (1), theta = arctan(2 l / D), D the chassis
  diameter and l the heap height read as the lab reads it on a repose tester: at the
  apex, the highest grain top among the resting grains whose centre lies within
  ``max(0.1 R, 1.5 L)`` of the axis (R chassis radius, L grain length).
* ``angle_top5_deg``: Eq. (1) with l the median of the ``TOP_K`` highest grain tops
  in the same zone (the project's reading before the apex; one perched grain does
  not decide it).
* ``angle_profile_deg``: the free surface h(r) -- in radial bins one grain
  length wide, each split into up to 12 angular sectors (fewer near the axis, so
  that a sector's arc is at least one grain length), the highest grain top in
  each cell, then the median over the bin's sectors (an empty cell is the bare
  chassis, height 0) -- and a
  straight line fitted to h(r) over the flanks 0.25 R <= r <= 0.85 R, which
  leaves out the rounded apex and the rim where grains fall off.
"""
from __future__ import annotations

import math

import numpy as np

TOP_K = 5
SECTORS = 12
FLANK = (0.25, 0.85)

READINGS = {
    "angle_height_deg": "Eq. 1, arctan(2 l / D), l the apex: the highest grain top of a resting grain "
                        "whose centre lies within max(0.1 R, 1.5 L) of the chassis axis",
    "angle_top5_deg": "Eq. 1 with l the median of the five highest grain tops in the same axis zone",
    "angle_profile_deg": "slope of a straight line fitted to the free surface h(r) over 0.25 R <= r <= 0.85 R",
}


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (m, 3) by unit quaternions ``q`` (n, 4: w, x, y, z) -> (n, m, 3)."""
    w, u = q[:, :1, None], q[:, None, 1:]
    vv = v[None, :, :]
    t = 2.0 * np.cross(u, vv)
    return vv + w * t + np.cross(u, t)


def grain_tops(pos: np.ndarray, quat: np.ndarray, offsets: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Highest point of each clump [m]: max over members of (centre + q*offset).z + r."""
    members = pos[:, None, :] + quat_rotate(quat, offsets)
    return (members[:, :, 2] + radii[None, :]).max(axis=1)


def member_positions(pos: np.ndarray, quat: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Member sphere centres of every clump, shape (n * members, 3) [m]."""
    return (pos[:, None, :] + quat_rotate(quat, offsets)).reshape(-1, 3)


def surface_profile(r: np.ndarray, theta: np.ndarray, top: np.ndarray, radius: float,
                    bin_width: float) -> tuple[np.ndarray, np.ndarray]:
    """Free-surface height h(r): radial bin centres [m] and median-over-sectors heights [m]."""
    edges = np.arange(0.0, radius + 1e-12, bin_width)
    if edges[-1] < radius:
        edges = np.append(edges, radius)
    nb = len(edges) - 1
    centres = 0.5 * (edges[:-1] + edges[1:])
    # Sectors per bin: arcs at least one grain long, else small central bins are mostly empty.
    n_sec = np.clip((2 * math.pi * centres / bin_width).astype(int), 1, SECTORS)
    rb = np.clip(np.searchsorted(edges, r, side="right") - 1, 0, nb - 1)
    sb = np.minimum(((theta + math.pi) / (2 * math.pi) * n_sec[rb]).astype(int), n_sec[rb] - 1)
    cell = np.full((nb, SECTORS), np.nan)
    for b in range(nb):
        cell[b, : n_sec[b]] = 0.0
    np.fmax.at(cell, (rb, sb), np.maximum(top, 0.0))
    return centres, np.nanmedian(cell, axis=1)


def heap_angles(x: np.ndarray, y: np.ndarray, top: np.ndarray, chassis_diameter: float,
                grain_length: float, resting: np.ndarray | None = None) -> dict:
    """The three repose-angle readings of a heap on a chassis centred at the origin.

    Parameters
    ----------
    x, y : array
        Grain centre coordinates [m] (grains on the chassis only).
    top : array
        Height of each grain's highest point above the chassis top [m].
    chassis_diameter : float
        D [m].
    grain_length : float
        L [m], sets the apex search radius and the profile bin width.
    resting : bool array, optional
        Grains that may give the apex (touching the heap, not in flight); default all.

    Returns
    -------
    dict
        ``angle_height_deg`` and ``heap_height_mm`` (apex), ``angle_top5_deg`` and
        ``heap_height_top5_mm`` (median of the five highest), ``angle_profile_deg``,
        ``profile_fit_r2``, ``surface_profile`` (``r_mm``, ``h_mm`` lists); NaN where
        the zone holds no grain.
    """
    radius = chassis_diameter / 2.0
    r = np.hypot(x, y)
    theta = np.arctan2(y, x)
    out: dict = {"angle_height_deg": float("nan"), "heap_height_mm": float("nan"),
                 "angle_top5_deg": float("nan"), "heap_height_top5_mm": float("nan"),
                 "angle_profile_deg": float("nan"), "profile_fit_r2": float("nan"),
                 "surface_profile": {"r_mm": [], "h_mm": []}}
    if len(r) == 0:
        return out
    zone = r < max(0.1 * radius, 1.5 * grain_length)
    rest = zone if resting is None else zone & np.asarray(resting, dtype=bool)

    def eq1(height: float) -> float:
        return math.degrees(math.atan(2.0 * height / chassis_diameter))

    if rest.any():
        apex = float(top[rest].max())
        out["heap_height_mm"], out["angle_height_deg"] = apex * 1e3, eq1(apex)
    if zone.any():
        top5 = float(np.median(np.sort(top[zone])[-TOP_K:]))
        out["heap_height_top5_mm"], out["angle_top5_deg"] = top5 * 1e3, eq1(top5)
    rc, h = surface_profile(r, theta, top, radius, grain_length)
    out["surface_profile"] = {"r_mm": [round(v * 1e3, 4) for v in rc],
                              "h_mm": [round(v * 1e3, 4) for v in h]}
    flank = (rc >= FLANK[0] * radius) & (rc <= FLANK[1] * radius)
    if flank.sum() >= 2:
        slope, intercept = np.polyfit(rc[flank], h[flank], 1)
        fit = slope * rc[flank] + intercept
        ss_tot = float(((h[flank] - h[flank].mean()) ** 2).sum())
        out["angle_profile_deg"] = math.degrees(math.atan(max(-slope, 0.0)))
        out["profile_fit_r2"] = 1.0 - float(((h[flank] - fit) ** 2).sum()) / ss_tot if ss_tot > 0 else float("nan")
    return out
