"""The eye as surfaces of revolution made of cones traced from a 2D cross section (paper 3.1).

A profile is a chain of (z, radius) points in mm; each pair of neighbours is one cone frustum.
The default profile follows paper Figure 6: a sclera sphere of radius 11.5 mm and a cornea sphere of
7.8 mm whose centres are 4.7 mm apart.  The origin is the corneal apex, +z points into the eye.
The iris is a shallow cone (pupillary margin in front of the root), and each painted layer is the same
profile moved forward by its number times the layer spacing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple

from .model import Cone, GeometrySpec, Profile

Point = Tuple[float, float]
AXIS_EPSILON = 1e-3     # mm: a radius of exactly 0 puts a NaN normal at a cone's apex
SCLERA_OVERLAP_MM = 0.12


def cones_from_profile(points: Sequence[Point]) -> Tuple[Cone, ...]:
    """Consecutive profile points -> cone frustums (degenerate zero-height pairs are refused)."""
    out = []
    for (z0, r0), (z1, r1) in zip(points, points[1:]):
        if abs(z1 - z0) < 1e-6:
            raise ValueError(f"profile points ({z0}, {r0}) and ({z1}, {r1}) have the same z: a degenerate cone")
        out.append(Cone(z0, max(r0, AXIS_EPSILON), z1, max(r1, AXIS_EPSILON)))
    return tuple(out)


def sphere_arc(centre_z: float, radius: float, z_from: float, z_to: float, segment: float) -> List[Point]:
    """Points on a sphere's profile (centre on the axis) from z_from to z_to, spaced by arc length."""
    a0 = math.acos(max(-1.0, min(1.0, (centre_z - z_from) / radius)))
    a1 = math.acos(max(-1.0, min(1.0, (centre_z - z_to) / radius)))
    n = max(2, int(math.ceil(abs(a1 - a0) * radius / segment)))
    pts = []
    for i in range(n + 1):
        a = a0 + (a1 - a0) * i / n
        pts.append((round(centre_z - radius * math.cos(a), 6), round(radius * math.sin(a), 6)))
    return pts


@dataclass(frozen=True)
class EyeProfile:
    """The resolved cross section, plus the derived landmarks other stages need."""
    profile: Profile
    junction: Point              # where cornea meets sclera (the limbus)
    pupil_radius: float
    iris_radius: float


def default_profile(g: GeometrySpec) -> EyeProfile:
    cornea_centre = g.cornea_radius
    sclera_centre = g.cornea_radius + g.sphere_distance
    # The two spheres meet where (z-zc)^2 - (z-zs)^2 = Rc^2 - Rs^2.
    zj = (cornea_centre + sclera_centre) / 2 + (g.cornea_radius ** 2 - g.sclera_radius ** 2) / (
        2 * (sclera_centre - cornea_centre))
    rj = math.sqrt(g.cornea_radius ** 2 - (zj - cornea_centre) ** 2)
    seg = g.segment_length

    # The front of the cornea shows its facets in every reflection; its back face (no reflection)
    # and the sclera (diffuse) hide them at coarser steps, and each cone costs render time.
    cornea_front = sphere_arc(cornea_centre, g.cornea_radius, 0.0, zj, seg)
    back_radius = g.cornea_radius - g.cornea_thickness
    rim_back_z = zj + 0.1
    cornea_back = sphere_arc(cornea_centre, back_radius, g.cornea_thickness, rim_back_z, seg * 2.5)
    # The sclera reaches a little past the junction, inside the cornea's edge (as the real limbus
    # overlaps it): rays that enter the cornea right at its edge would otherwise slip between the
    # rim and the limbus cone and draw a thin dark-and-light line around the iris.
    r_overlap = rj - SCLERA_OVERLAP_MM
    z_overlap = sclera_centre - math.sqrt(g.sclera_radius ** 2 - r_overlap ** 2)
    sclera = sphere_arc(sclera_centre, g.sclera_radius, z_overlap, sclera_centre + g.sclera_radius, seg * 3)

    iris_root_z = zj + 0.75
    r_iris = g.iris_diameter / 2
    r_pupil = g.pupil_diameter / 2
    iris = ((round(iris_root_z - g.iris_rise, 6), r_pupil), (round(iris_root_z, 6), r_iris))
    prof = Profile(sclera=tuple(sclera), cornea_front=tuple(cornea_front), cornea_back=tuple(cornea_back),
                   iris=iris)
    return EyeProfile(prof, (round(zj, 6), round(rj, 6)), r_pupil, r_iris)


def resolve_profile(g: GeometrySpec) -> EyeProfile:
    """The recipe's own profile if it gave one (its iris points define pupil and iris radii)."""
    if g.profile is None:
        return default_profile(g)
    p = g.profile
    zj, rj = p.cornea_front[-1]
    return EyeProfile(p, (zj, rj), p.iris[0][1], p.iris[-1][1])


def iris_layer_points(eye: EyeProfile, number: int, spacing: float) -> Tuple[Point, ...]:
    """Layer `number` (0 = the opaque base) is the iris profile moved forward by number*spacing."""
    dz = number * spacing
    return tuple((round(z - dz, 6), r) for z, r in eye.profile.iris)


def iris_z_at(points: Sequence[Point], radius: float) -> float:
    """z of a (piecewise linear) iris profile at a given radius, extrapolating at the ends."""
    pts = sorted(points, key=lambda p: p[1])
    for (z0, r0), (z1, r1) in zip(pts, pts[1:]):
        if radius <= r1 or (z1, r1) == pts[-1]:
            t = (radius - r0) / (r1 - r0) if r1 != r0 else 0.0
            return z0 + t * (z1 - z0)
    return pts[-1][0]


def sclera_radius_at(eye: EyeProfile, z: float) -> float:
    pts = eye.profile.sclera
    for (z0, r0), (z1, r1) in zip(pts, pts[1:]):
        if z0 <= z <= z1:
            return r0 + (r1 - r0) * (z - z0) / (z1 - z0)
    return pts[0][1]


def limbus_cone(eye: EyeProfile, top_points: Sequence[Point], width: float, spacing: float) -> Cone:
    """A small cone just in front of the top-most layer, from inside the limbus out to the sclera
    (paper 3.3): its opacity ramps from transparent (inner edge) to opaque (where it meets the sclera)."""
    zj, rj = eye.junction
    r_in = max(rj - width, eye.pupil_radius + 0.5)
    z_in = iris_z_at(top_points, r_in) - spacing
    z_out = zj + 0.15
    r_out = sclera_radius_at(eye, z_out) + 0.02
    return Cone(round(z_in, 6), round(r_in, 6), round(z_out, 6), round(r_out, 6))


def pupil_margin_cone(eye: EyeProfile, top_points: Sequence[Point], spacing: float, width: float = 0.15) -> Cone:
    """A narrow cone over the pupillary margin that softens its hard edge (paper 3.3)."""
    r0 = eye.pupil_radius
    r1 = r0 + width
    return Cone(round(iris_z_at(top_points, r0) - spacing, 6), r0,
                round(iris_z_at(top_points, r1) - spacing, 6), round(r1, 6))


def stack_clearance(eye: EyeProfile, layers: int, spacing: float) -> float:
    """How far (mm) the top layer stays behind the cornea's back surface; negative = they collide."""
    top = iris_layer_points(eye, layers + 1, spacing)   # +1: the limbus/pupil cones sit above
    worst = math.inf
    back = eye.profile.cornea_back
    for z, r in top:
        for (z0, r0), (z1, r1) in zip(back, back[1:]):
            lo, hi = sorted((r0, r1))
            if lo <= r <= hi and hi > lo:
                zb = z0 + (z1 - z0) * (r - r0) / (r1 - r0)
                worst = min(worst, z - zb)
    return worst
