"""The eye as surfaces of revolution made of cones traced from a 2D cross section (paper 3.1).

A profile is a chain of (z, radius) points in mm; each pair of neighbours is one cone frustum.
The default profile follows paper Figure 6: a sclera sphere of radius 11.5 mm and a cornea sphere of
7.8 mm whose centres are 4.7 mm apart.  The origin is the corneal apex, +z points into the eye.
The iris is a shallow cone (pupillary margin in front of the root), and each painted layer is the same
profile moved forward by its number times the layer spacing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import List, Optional, Sequence, Tuple

from iriscompile.model import Cone, GeometrySpec, Profile, SphereZone

Point = Tuple[float, float]
AXIS_EPSILON = 1e-3     # mm: a radius of exactly 0 puts a NaN normal at a cone's apex
SCLERA_OVERLAP_MM = 0.12
CORNEA_UNDER_SCLERA_MM = 0.08   # how far the corneal front runs on under the sclera (along the axis)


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
    """The resolved cross section, plus the derived landmarks other stages need.
    `profile.iris` is the iris surface cut where the rendered pupil's hole begins (`inner_radius`,
    the nearest its boundary comes to the axis); `pupil_radius` is the painting's own margin there
    when nothing is dilated."""
    profile: Profile
    junction: Point              # where cornea meets sclera (the limbus)
    pupil_radius: float
    iris_radius: float
    inner_radius: float = 0.0    # where the iris cones begin (the pupil hole's nearest point)
    outer_pupil: float = 0.0     # the farthest the pupil's boundary reaches from the axis
    # (centre z, radius) of the spheres the default profile's sclera and corneal front lie on, so
    # that the scene draws them smooth (sphere_zone); None for a recipe's own profile.
    sclera_sphere: Optional[Tuple[float, float]] = None
    cornea_sphere: Optional[Tuple[float, float]] = None


def cut_iris(points: Sequence[Point], inner: float) -> Tuple[Point, ...]:
    """The iris surface from radius `inner` out to the root: the margin moves with the pupil, the
    surface itself stays (extended along its first segment when the pupil is smaller than painted)."""
    pts = sorted(points, key=lambda p: p[1])
    out = [(round(iris_z_at(pts, inner), 6), round(inner, 6))]
    out += [p for p in pts if p[1] > inner + 1e-6]
    return tuple(out)


def with_pupil(eye: EyeProfile, inner: float, outer: float) -> EyeProfile:
    """The eye with the iris cut at the rendered pupil (dilation.edge_extent)."""
    iris = cut_iris(eye.profile.iris, inner)
    return replace(eye, profile=replace(eye.profile, iris=iris), inner_radius=inner, outer_pupil=outer)


def rotation_centre_z(g: GeometrySpec) -> float:
    """Where the eye turns when it gazes: the centre of the sclera's sphere, on the axis (a recipe's
    own profile is taken to keep the default sphere's centre)."""
    return g.cornea_radius + g.sphere_distance


def default_profile(g: GeometrySpec) -> EyeProfile:
    cornea_centre = g.cornea_radius
    sclera_centre = rotation_centre_z(g)
    # The two spheres meet where (z-zc)^2 - (z-zs)^2 = Rc^2 - Rs^2.
    zj = (cornea_centre + sclera_centre) / 2 + (g.cornea_radius ** 2 - g.sclera_radius ** 2) / (
        2 * (sclera_centre - cornea_centre))
    rj = math.sqrt(g.cornea_radius ** 2 - (zj - cornea_centre) ** 2)
    seg = g.segment_length

    # The scene draws the corneal front and the sclera as the spheres these points lie on
    # (sphere_zone): as cones, the front showed its facets as rings in every catch-light and the
    # sclera as stepped bands. The points still give the landmarks (the rim, the limbus) and the
    # cones of a label or a custom profile; the back face (no reflection) stays cones.
    # The front runs on a little past the junction, under the sclera (the cornea's sphere lies
    # inside the sclera's there): ending exactly where the two surfaces meet left a seam of
    # coincident edges that rays slipped through, a dotted dark line round the limbus.
    cornea_front = sphere_arc(cornea_centre, g.cornea_radius, 0.0, zj, seg)
    cornea_front += sphere_arc(cornea_centre, g.cornea_radius, zj, zj + CORNEA_UNDER_SCLERA_MM, seg)[1:]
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
    # the iris surface as painted, at the reference pupil; the rendered pupil cuts it (with_pupil)
    r_pupil = g.reference_pupil_diameter / 2
    iris = ((round(iris_root_z - g.iris_rise, 6), r_pupil), (round(iris_root_z, 6), r_iris))
    prof = Profile(sclera=tuple(sclera), cornea_front=tuple(cornea_front), cornea_back=tuple(cornea_back),
                   iris=iris)
    return EyeProfile(prof, (round(zj, 6), round(rj, 6)), r_pupil, r_iris,
                      sclera_sphere=(sclera_centre, g.sclera_radius), cornea_sphere=(cornea_centre, g.cornea_radius))


def sphere_zone(sphere: Optional[Tuple[float, float]], points: Sequence[Point]) -> Optional[SphereZone]:
    """The smooth surface a profile's points were traced from: its sphere between the first and the
    last point (None when the profile is the recipe's own, a chain of cones)."""
    if sphere is None:
        return None
    centre, radius = sphere
    return SphereZone(round(centre, 6), round(radius, 6), points[0][0], points[-1][0])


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


def limbus_cones(eye: EyeProfile, top_points: Sequence[Point], width: float, spacing: float) -> Tuple[Cone, ...]:
    """The limbus (paper 3.3): just in front of the top-most layer, from inside the limbus out to the
    sclera; its opacity ramps from transparent (inner edge) to opaque (where it meets the sclera).
    Two cones: inside the anterior chamber's rim it lies parallel to the layers (the chamber's back
    face follows it: a steeper face there would turn oblique camera rays back by total internal
    reflection, a black band along the limbus); beyond the rim, under the sclera, it rises to meet
    the sclera's inside."""
    zj, rj = eye.junction
    r_rim = rim_radius(eye)
    r_in = max(rj - width, max(eye.pupil_radius, eye.outer_pupil) + 0.5)
    z_in = iris_z_at(top_points, r_in) - spacing
    z_out = zj + 0.15
    r_out = max(sclera_radius_at(eye, z_out) - 0.02, r_rim + 0.05)   # just under the sclera
    if r_in >= r_rim - 0.05:
        return (Cone(round(z_in, 6), round(r_in, 6), round(z_out, 6), round(r_out, 6)),)
    z_rim = iris_z_at(top_points, r_rim) - spacing
    return (Cone(round(z_in, 6), round(r_in, 6), round(z_rim, 6), round(r_rim, 6)),
            Cone(round(z_rim, 6), round(r_rim, 6), round(z_out, 6), round(r_out, 6)))


def rim_radius(eye: EyeProfile) -> float:
    """Where the anterior chamber's rim stands: the corneal front's last radius (a little past the
    junction, under the sclera, in the default profile)."""
    return eye.profile.cornea_front[-1][1]


PUPIL_MARGIN_MM = 0.15   # how wide the softened pupillary margin is


def pupil_margin_cone(eye: EyeProfile, top_points: Sequence[Point], spacing: float,
                      width: float = PUPIL_MARGIN_MM) -> Cone:
    """A narrow cone over the pupillary margin that softens its hard edge (paper 3.3); it spans the
    whole margin of an off-centre or elliptical pupil, whose map says where the ramp lies."""
    r0 = eye.inner_radius
    r1 = max(eye.outer_pupil, r0) + width
    return Cone(round(iris_z_at(top_points, r0) - spacing, 6), r0,
                round(iris_z_at(top_points, r1) - spacing, 6), round(r1, 6))


def chamber_back(eye: EyeProfile, top_points: Sequence[Point], limbus: Sequence[Cone], spacing: float,
                 gap: float) -> Tuple[Point, ...]:
    """The anterior chamber's back face, from the axis out to the limbus: `gap` in front of the
    frontmost paint (the pupil margin and limbus cones lie one layer above `top_points`), so camera
    rays leave the dielectric in the thin gap just before they reach the paint.

    Over the pupil it closes towards the axis (slightly convex: a flat disc would be a degenerate
    cone); across the iris it follows the layer stack; from the limbus cone's inner edge it follows
    that cone out to the rim, where it meets the corneal front (`rim_radius`)."""
    r_rim = rim_radius(eye)
    first = limbus[0]
    front = [(z - spacing - gap, r) for z, r in top_points if r < first.r0 - 1e-6]
    z_at_inner = iris_z_at(top_points, eye.inner_radius) - spacing - gap
    pts = [(round(z_at_inner - 0.002, 6), AXIS_EPSILON)]
    pts += [(round(z, 6), r) for z, r in front]
    t = (r_rim - first.r0) / (first.r1 - first.r0)
    pts.append((round(first.z0 - gap, 6), first.r0))
    pts.append((round(first.z0 + t * (first.z1 - first.z0) - gap, 6), round(r_rim, 6)))
    return tuple(pts)


def aqueous_back(back: Sequence[Point], inset: float) -> Tuple[Point, ...]:
    """The aqueous humour's back face when its ior differs from the cornea's: `inset` in front of
    the chamber's, so the two surfaces never coincide (POV-Ray skips a second hit that close)."""
    return tuple((round(z - inset, 6), r) for z, r in back)


def pupil_backstop(eye: EyeProfile, gap: float) -> Tuple[Point, ...]:
    """The posterior pigment epithelium (paper 2.2: it "appears black macroscopically"): the base
    layer's surface moved `gap` back, closed across the pupil, so whatever a ray sees through the
    pupil is black in every view and every light."""
    base = [(z + gap, r) for z, r in eye.profile.iris]
    z0 = base[0][0]
    return tuple([(round(z0 + 0.002, 6), AXIS_EPSILON)] + [(round(z, 6), r) for z, r in base])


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
