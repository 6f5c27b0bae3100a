"""The optimised scene (layers pre-composited in 2D, iriscompile/eye/depthgroups.py) gives the same
picture as the exact one (every layer its own cone, equations 1 and 2 literally)."""
from pathlib import Path


from conftest import compile_recipe
from iriscompile.eye import depthgroups
from iriscompile import pipeline
from iriscompile.compiler.compare import compare
from iriscompile.model import Options

ROOT = Path(__file__).resolve().parent.parent
RECIPE = str(ROOT / "recipes" / "brown-12.yaml")
SIZE = 128


def render(tmp_path, name, **kw):
    opts = Options(width=SIZE, height=SIZE, quality="preview", antialias=0.3, **kw)
    _, scene, text = compile_recipe(RECIPE, opts)
    out = tmp_path / f"{name}.png"
    pipeline.render_scene(scene, text, str(out))
    return scene, text, str(out)


def exact_and_optimised(tmp_path, **kw):
    """Both renders of a view at once (the optimised one is done while the exact one traces)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        exact = pool.submit(render, tmp_path, "exact", exact=True, **kw)
        optimised = pool.submit(render, tmp_path, "optimised", **kw)
        return exact.result(), optimised.result()


def test_front_view_matches_the_exact_scene_within_the_golden_tolerance(tmp_path):
    (exact_scene, exact_sdl, exact), (opt_scene, opt_sdl, opt) = exact_and_optimised(tmp_path)
    assert len(exact_scene.layers) == 12 and not exact_scene.composites
    assert not opt_scene.layers and 1 <= len(opt_scene.composites) <= 2
    assert exact_sdl.count("IC_PaintedLayer(") == 12 and opt_sdl.count("IC_CompositeLayer(") >= 1
    result = compare(opt, exact, str(tmp_path / "diff.png"))       # the golden limits
    assert result.passed, result.summary()


def test_oblique_view_matches_within_a_looser_tolerance(tmp_path):
    """Parallax between layers shows obliquely (at 512 px the optimiser keeps more depth groups
    there, see below); the limit is looser: rms 0.02 and 2% of pixels past 0.1."""
    (_, _, exact), (_, _, opt) = exact_and_optimised(tmp_path, view="oblique")
    result = compare(opt, exact, str(tmp_path / "diff.png"), rms_limit=0.02, fail_fraction=0.02)
    assert result.passed, result.summary()


def test_groups_follow_the_parallax_budget():
    recipe = pipeline.load(str(ROOT / "recipes" / "blue-50.yaml"))
    from iriscompile.compiler import scene as scenelib
    from iriscompile.textures import load_manifest

    specs = load_manifest()
    front = scenelib.resolve(recipe, Options(width=512, height=512, exact=True), specs)
    oblique = scenelib.resolve(recipe, Options(width=512, height=512, exact=True, view="oblique"), specs)
    small = scenelib.resolve(recipe, Options(width=128, height=128, exact=True), specs)
    spacing = recipe.geometry.layer_spacing
    n_front = len(depthgroups.group_layers(front, spacing, "front"))
    n_oblique = len(depthgroups.group_layers(oblique, spacing, "oblique"))
    n_small = len(depthgroups.group_layers(small, spacing, "front"))
    assert n_small <= n_front < n_oblique
    assert sum(len(g) for g in depthgroups.group_layers(oblique, spacing, "oblique")) == 50


def test_the_parallax_field_is_where_the_camera_meets_each_layer():
    """parallax.field: without a cornea, a layer lifted by L towards the camera is read at
    p + L F with F = -d_xy / (d_z - grad f . d_xy), d the straight ray from the camera to p; through
    the cornea, each aimed ray lands on its texel, and the field reads the near side's paint towards
    the camera (+x in the oblique view)."""
    import numpy as np
    from dataclasses import replace
    from iriscompile.compiler import scene as scenelib
    from iriscompile.eye import parallax
    from iriscompile.eye.composite import disc_coordinates
    from iriscompile.textures import load_manifest

    recipe = pipeline.load(str(ROOT / "recipes" / "blue-50.yaml"))
    oblique = scenelib.resolve(recipe, Options(width=256, height=256, exact=True, view="oblique"), load_manifest())
    assert parallax.applies(oblique) and not parallax.applies(replace(oblique, view="front"))
    size, depth = 64, 0.1
    bare = replace(oblique, show_cornea=False)
    fx, fy, fr = parallax.field(bare, size, depth)
    x, y = disc_coordinates(size, bare.iris_radius)
    (r0, z0), (r1, z1) = [(c.r0, c.z0) for c in bare.base.cones[:1]][0], [(c.r1, c.z1) for c in bare.base.cones[-1:]][0]
    slope = (z1 - z0) / (r1 - r0)
    r = np.hypot(x, y)
    ring = (r > r0 + 0.5) & (r < r1 - 0.5)
    z = z0 + (r - r0) * slope - depth
    cam = np.array(bare.camera.location)
    d = np.stack([x - cam[0], y - cam[1], z - cam[2]])
    grad = slope * (x * d[0] + y * d[1]) / r
    want = -d[:2] / (d[2] - grad)
    # traced every FIELD_STEP texels and interpolated: within 0.5%, 0.3 um at a group's largest lift
    assert np.abs(fx - want[0])[ring].max() < 5e-3 and np.abs(fy - want[1])[ring].max() < 5e-3
    assert np.abs(fr - (x * fx + y * fy) / r)[ring].max() < 1e-4    # float32 differences over 0.01 mm

    fx, fy, fr = parallax.field(oblique, size, depth)
    assert np.all(np.isfinite(fx)) and np.median(fx[ring]) > 0.5          # the camera is at +x
    knots = parallax._profile(oblique.base.cones)
    pick = np.nonzero(ring.ravel())[0][::37]
    target = np.stack([x.ravel()[pick], y.ravel()[pick], (z0 + (r.ravel()[pick] - r0) * slope - depth)])
    aim = target.copy()
    for _ in range(parallax.AIM_STEPS):
        p, _, _ = parallax._trace(oblique, aim, (knots[0], knots[1] - depth))
        aim[:2] += np.nan_to_num(target[:2] - p[:2])
    p, _, _ = parallax._trace(oblique, aim, (knots[0], knots[1] - depth))
    seen = np.isfinite(p[0])
    assert seen.mean() > 0.8 and np.abs(p[:2] - target[:2])[:, seen].max() < 1e-3     # 1 um; a 512 px pixel is 27


def test_oblique_groups_with_the_parallax_baked_in_span_what_front_ones_do():
    from iriscompile.eye import parallax

    recipe = pipeline.load(str(ROOT / "recipes" / "blue-50.yaml"))
    from iriscompile.compiler import scene as scenelib
    from iriscompile.textures import load_manifest

    specs = load_manifest()
    front = scenelib.resolve(recipe, Options(width=512, height=512, exact=True), specs)
    oblique = scenelib.resolve(recipe, Options(width=512, height=512, exact=True, view="oblique"), specs)
    spacing = recipe.geometry.layer_spacing
    baked = depthgroups.group_layers(oblique, spacing, "oblique", baked=parallax.applies(oblique))
    assert len(baked) == len(depthgroups.group_layers(front, spacing, "front")) == 2
    assert len(depthgroups.group_layers(oblique, spacing, "oblique")) == 11      # without it


def test_a_kept_fields_digest_is_kept_and_a_changed_one_is_not():
    """depthgroups._field_digest keeps the digest of read-only fields (parallax.py's kept ones) by
    the arrays themselves: asked again it gives the same digest; other lifts, other arrays, or a
    field that can still change are digested afresh."""
    import numpy as np
    from iriscompile.eye.composite import Parallax

    rng = np.random.default_rng(2)
    f = [rng.random((8, 8), dtype=np.float32) for _ in range(3)]
    for a in f:
        a.flags.writeable = False
    seen = Parallax((0.1, 0.2), -0.15, *f)
    first = depthgroups._field_digest(seen)
    assert depthgroups._field_digest(Parallax((0.1, 0.2), -0.15, *f)) == first
    assert depthgroups._field_digest(Parallax((0.1, 0.25), -0.15, *f)) != first
    copy = [a.copy() for a in f]
    assert depthgroups._field_digest(Parallax((0.1, 0.2), -0.15, *copy)) == first     # the same values
    copy[0][0, 0] += 1.0
    assert depthgroups._field_digest(Parallax((0.1, 0.2), -0.15, *copy)) != first     # writeable: not kept
    assert depthgroups._field_digest(None) == ""
