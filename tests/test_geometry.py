"""Profile -> cones (paper 3.1) and the iris stack."""
import math
from pathlib import Path

import pytest

from iriscompile.eye import geometry
from iriscompile.model import GeometrySpec


def test_default_profile_follows_figure_6():
    eye = geometry.default_profile(GeometrySpec())
    zj, rj = eye.junction
    # cornea sphere r 7.8 centred at z 7.8; sclera r 11.5 centred 4.7 mm further back
    assert abs((zj - 7.8) ** 2 + rj ** 2 - 7.8 ** 2) < 1e-4
    assert abs((zj - 12.5) ** 2 + rj ** 2 - 11.5 ** 2) < 1e-4
    assert abs(rj - 5.771) < 1e-3 and abs(zj - 2.553) < 1e-3
    for z, r in eye.profile.cornea_front:
        assert abs(math.hypot(z - 7.8, r) - 7.8) < 1e-5
    for z, r in eye.profile.sclera:
        assert abs(math.hypot(z - 12.5, r) - 11.5) < 1e-5
    # the iris: 12 mm across, conical, the pupillary margin in front of (less z than) the root
    (zp, rp), (zr, rr) = eye.profile.iris
    assert rr == 6.0 and rp == 2.0 and zp < zr


def test_cones_chain_the_profile_points():
    pts = [(0.0, 0.0), (0.5, 2.0), (1.5, 3.0)]
    cones = geometry.cones_from_profile(pts)
    assert len(cones) == 2
    assert (cones[0].z1, cones[0].r1) == (cones[1].z0, cones[1].r0)
    assert cones[0].r0 == geometry.AXIS_EPSILON      # never exactly 0 (NaN normal at the apex)


def test_zero_height_cone_is_refused():
    with pytest.raises(ValueError, match="degenerate"):
        geometry.cones_from_profile([(0.0, 1.0), (0.0, 2.0)])


def sagitta(points, centre_z, radius):
    """Largest distance from the sphere to the middle of a chord."""
    worst = 0.0
    for (z0, r0), (z1, r1) in zip(points, points[1:]):
        zm, rm = (z0 + z1) / 2, (r0 + r1) / 2
        worst = max(worst, radius - math.hypot(zm - centre_z, rm))
    return worst


def test_smaller_segments_give_a_smoother_surface():
    coarse = geometry.default_profile(GeometrySpec(segment_length=0.5))
    fine = geometry.default_profile(GeometrySpec(segment_length=0.1))
    assert len(fine.profile.cornea_front) > 4 * (len(coarse.profile.cornea_front) - 1)
    s_coarse = sagitta(coarse.profile.cornea_front, 7.8, 7.8)
    s_fine = sagitta(fine.profile.cornea_front, 7.8, 7.8)
    assert s_fine < s_coarse / 20          # the sagitta falls with the square of the segment length


def test_layers_stack_forward_by_the_spacing():
    eye = geometry.default_profile(GeometrySpec())
    base = geometry.iris_layer_points(eye, 0, 0.005)
    tenth = geometry.iris_layer_points(eye, 10, 0.005)
    for (zb, rb), (zt, rt) in zip(base, tenth):
        assert rb == rt and abs((zb - zt) - 0.05) < 1e-9


def test_stack_stays_behind_the_cornea():
    eye = geometry.default_profile(GeometrySpec())
    assert geometry.stack_clearance(eye, 70, 0.005) > 0.05
    assert geometry.stack_clearance(eye, 200, 0.05) < 0


def test_limbus_lies_on_the_stack_inside_the_chamber_then_meets_the_sclera():
    g = GeometrySpec()
    eye = geometry.default_profile(g)
    top = geometry.iris_layer_points(eye, 51, g.layer_spacing)
    inner, outer = geometry.limbus_cones(eye, top, g.limbus_width, g.layer_spacing)
    zj, rj = eye.junction
    rim = geometry.rim_radius(eye)
    assert inner.r0 < rj < rim == inner.r1 == outer.r0 < outer.r1
    for c in (inner,):    # one layer in front of the top layer, parallel to it
        for z, r in ((c.z0, c.r0), (c.z1, c.r1)):
            assert abs(geometry.iris_z_at(top, r) - g.layer_spacing - z) < 1e-6
    assert abs(outer.r1 - geometry.sclera_radius_at(eye, outer.z1)) < 0.05


def test_the_chamber_is_closed_and_stays_in_front_of_every_paint_surface():
    g = GeometrySpec()
    eye = geometry.with_pupil(geometry.default_profile(g), 2.0, 2.0)
    top = geometry.iris_layer_points(eye, 51, g.layer_spacing)
    limbus = geometry.limbus_cones(eye, top, g.limbus_width, g.layer_spacing)
    margin = geometry.pupil_margin_cone(eye, top, g.layer_spacing)
    back = geometry.chamber_back(eye, top, limbus, g.layer_spacing, g.layer_spacing)
    zj, rj = eye.junction
    rim = geometry.rim_radius(eye)
    assert back[0][1] == geometry.AXIS_EPSILON and back[-1][1] == rim    # from the axis to the rim
    # the rim stands under the sclera: the corneal front runs on past the junction inside it
    assert rim > rj and eye.profile.cornea_front[-1][0] > zj
    assert geometry.sclera_radius_at(eye, eye.profile.cornea_front[-1][0]) > rim
    paint = list(top) + [(margin.z0, margin.r0), (margin.z1, margin.r1), (limbus[0].z0, limbus[0].r0),
                         (limbus[0].z1, limbus[0].r1)]
    for z, r in paint:
        if r <= rim:
            gap = z - geometry.iris_z_at(back, r)
            assert gap >= g.layer_spacing - 1e-6, (z, r, gap)   # paint stays behind it, outside the solid
    front = eye.profile.cornea_front
    for z, r in back:
        assert z > geometry.iris_z_at(front, r) + 0.5 if r < 5 else True   # the chamber has depth


def test_the_backstop_closes_the_pupil_behind_the_base():
    eye = geometry.with_pupil(geometry.default_profile(GeometrySpec()), 1.5, 1.5)
    stop = geometry.pupil_backstop(eye, 0.005)
    assert stop[0][1] == geometry.AXIS_EPSILON and stop[1][1] == 1.5 and stop[-1][1] == eye.iris_radius
    for (z, r), (zb, rb) in zip(stop[1:], eye.profile.iris):
        assert r == rb and abs(z - zb - 0.005) < 1e-9


def test_the_default_sclera_and_cornea_are_drawn_as_smooth_spheres():
    """Cones showed their facets (bands on the sclera, rings in the catch-lights): the default
    profile's sclera and corneal front are sphere zones in the SDL, through the profile's end points;
    a recipe's own profile keeps its cones."""
    from iriscompile import pipeline
    from iriscompile.lang.recipe import load_recipe_text
    from iriscompile.model import Options

    root = Path(__file__).resolve().parent.parent
    recipe = pipeline.load(str(root / "recipes" / "minimal.yaml"))
    scene = pipeline.resolve(recipe, Options(width=64, height=64))
    eye = geometry.default_profile(GeometrySpec())
    assert scene.cornea_sphere == geometry.SphereZone(7.8, 7.8, 0.0, eye.profile.cornea_front[-1][0])
    assert scene.sclera_sphere == geometry.SphereZone(12.5, 11.5, eye.profile.sclera[0][0], 24.0)
    for zone in (scene.cornea_sphere, scene.sclera_sphere):      # the cones' ends lie on the sphere
        for z in (zone.z0, zone.z1):
            pts = eye.profile.cornea_front if zone is scene.cornea_sphere else eye.profile.sclera
            r = dict(pts)[z]
            assert abs(math.hypot(r, z - zone.centre_z) - zone.radius) < 1e-5
    sdl = pipeline.emit(scene)
    assert "#declare IC_Cornea_Surface = IC_SphereZone(7.800000, 7.800000, 0.000000," in sdl
    assert "IC_Sclera(IC_Sclera_Surface," in sdl and "IC_Cornea(IC_Cornea_Surface," in sdl
    assert "IC_Sclera_Surface_Cones" not in sdl

    custom = load_recipe_text(         # a custom profile (test_hostile's valid one): its points are its cones
        "base: {colour: titanium_white}\nlayers: [{component: stroma, colour: cobalt_blue, repeat: 3}]\n"
        "geometry:\n  profile:\n    sclera: [[2.4, 5.65], [12.5, 11.5], [24, 0.5]]\n"
        "    cornea_front: [[0, 0], [1.2, 4.2], [2.5, 5.8]]\n    cornea_back: [[0.55, 0], [1.5, 4.0], [2.6, 5.7]]\n"
        "    iris: [[2.9, 2.0], [3.1, 4.0], [3.3, 6.0]]\n")
    scene = pipeline.resolve(custom, Options(width=64, height=64))
    assert scene.cornea_sphere is None and scene.sclera_sphere is None
    sdl = pipeline.emit(scene)
    assert "#declare IC_Sclera_Surface = IC_Revolution(IC_Sclera_Surface_Cones)\n" in sdl
    assert "#declare IC_Cornea_Surface = IC_Revolution(IC_Cornea_Surface_Cones)\n" in sdl
