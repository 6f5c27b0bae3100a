"""Seeded mutation fuzzing of the bundled recipes (issue 7).

Each case mutates one of recipes/*.yaml (text edits: bytes, lines, numbers, words, indentation,
truncation; or tree edits: a value replaced, a key dropped or added) and runs
`pipeline.load` + `resolve` + `emit`. A case must either compile to SDL that passes the hostile
tests' cleanliness check, or raise RecipeError whose every diagnostic has a position in the file —
never any other exception. A sample of the compiled mutants is rendered by povray (16x16, draft),
which must not fail.

    IRISCOMPILE_FUZZ_CASES=5000 IRISCOMPILE_FUZZ_SEED=7 .venv/bin/python -m pytest -q tests/test_fuzz.py
(`make fuzz` runs 5000). The default is 300 cases and 6 renders.
"""
from __future__ import annotations

import importlib.util
import math
import os
import random
import re
import traceback
from pathlib import Path

import pytest
import yaml

from iriscompile import pipeline
from iriscompile.diagnostics import RecipeError
from iriscompile.model import Options

_spec = importlib.util.spec_from_file_location("_hostile_helpers", Path(__file__).with_name("test_hostile.py"))
_h = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_h)

ROOT = Path(__file__).resolve().parent.parent
RECIPES = sorted((ROOT / "recipes").glob("*.yaml"))
N_CASES = int(os.environ.get("IRISCOMPILE_FUZZ_CASES", "300"))
SEED = int(os.environ.get("IRISCOMPILE_FUZZ_SEED", "20240607"))
N_RENDERS = max(6, N_CASES // 50)
MAX_RENDER_LAYERS = 16          # keep renders fast: povray's parse time grows with the layers' PNGs

NUMBERS = ["0", "-1", "1", "0.5", "1.0", "-0.0", "1e9", "1.0e+999", "-.inf", ".inf", ".nan", "0x10", "017",
           "16", "8192", "8193", "100000", "2147483648", "1e-9", "0.001", "3.5", "9", "14", "1_000", "~", "''",
           "true", "[]", "{}", "[0, 0]", "[[0, 1], [0, 1]]"]
WORDS = ["stroma", "collarette", "sphincter", "limbus", "pupil", "titanium_white", "cobalt_blue", "raw_umber",
         "ivory_black", "mix", "ratio", "colour", "component", "components", "texture", "file", "rotate", "repeat",
         "opacity", "enabled", "name", "note", "style", "seed", "layers", "base", "under", "family", "render",
         "geometry", "profile", "width", "height", "quality", "final", "draft", "oblique", "flat", "smeared",
         "detail", "base-blue-1", "stroma-detail-1", "sclera-vessels", "../x.png", "/etc/passwd", "a.png",
         "'\"; #system \"id\" //'", "'} #include \"/etc/passwd\"'", "\"\\n#declare X=1;\"", "'\u00e9\U0001F441'",
         "&a", "*a", "!!python/object/apply:os.system", "!!binary", "<<", "? x", "- ", ": ", "|", ">"]
CHARS = list(":-[]{}\"',&*!#|>%@` \t\n\\") + ["\x00", "\x07", "\u2028", "\ufeff", "\xe9"]
VALUES = [None, True, False, 0, -1, 1, 0.5, 1e300, -1e-300, math.nan, math.inf, -math.inf, 2 ** 40, "", "x",
          "stroma", "cobalt_blue", "'; #include \"/etc/passwd\"", "} }\n#end", [], {}, [1, 2], ["stroma"] * 3,
          {"mix": ["titanium_white"]}, {"mix": ["titanium_white", "cobalt_blue"], "ratio": 2},
          {"component": "pupil"}, {"file": "../../etc/passwd"}, {"texture": "base-blue-2"}, [[0, 1], [0.5, 2]]]
KEYS = ["name", "note", "colour", "opacity", "repeat", "seed", "component", "components", "mix", "ratio",
        "texture", "file", "rotate", "width", "height", "quality", "view", "profile", "iris_diameter",
        "pupil_diameter", "layer_spacing", "bogus", "enabled", "style", "under", "family"]


# --- mutators ---------------------------------------------------------------------------------------

def _lines(text):
    return text.split("\n")


def m_delete_line(r, t):
    ls = _lines(t)
    del ls[r.randrange(len(ls))]
    return "\n".join(ls)


def m_duplicate_line(r, t):
    ls = _lines(t)
    i = r.randrange(len(ls))
    ls.insert(i, ls[i])
    return "\n".join(ls)


def m_swap_lines(r, t):
    ls = _lines(t)
    i, j = r.randrange(len(ls)), r.randrange(len(ls))
    ls[i], ls[j] = ls[j], ls[i]
    return "\n".join(ls)


def m_indent(r, t):
    ls = _lines(t)
    i = r.randrange(len(ls))
    ls[i] = r.choice(["  ", " ", "\t", ""]) + (ls[i][r.choice([0, 1, 2]):] if r.random() < 0.5 else ls[i])
    return "\n".join(ls)


def m_delete_char(r, t):
    i = r.randrange(max(1, len(t)))
    return t[:i] + t[i + 1:]


def m_insert_char(r, t):
    i = r.randrange(len(t) + 1)
    return t[:i] + r.choice(CHARS) + t[i:]


def m_number(r, t):
    nums = list(re.finditer(r"(?<![\w.#-])-?\d+(\.\d+)?(?![\w.])", t))
    if not nums:
        return m_insert_char(r, t)
    m = r.choice(nums)
    return t[:m.start()] + r.choice(NUMBERS) + t[m.end():]


def m_word(r, t):
    words = list(re.finditer(r"[A-Za-z_][A-Za-z0-9_-]*", t))
    m = r.choice(words)
    return t[:m.start()] + r.choice(WORDS) + t[m.end():]


def m_truncate(r, t):
    return t[:r.randrange(len(t) + 1)]


def m_append(r, t):
    return t + r.choice(["\nlayers: []\n", "\nbogus: 1\n", "\n  - {component: stroma, colour: cobalt_blue}\n",
                         "\n---\nname: x\n", "\nrender: {width: 1000000}\n", "\n" + "  " * 40 + "x: 1\n",
                         "\ngeometry: {pupil_diameter: 11, iris_diameter: 12}\n"])


def _walk(node, path=()):
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk(v, path + (i,))


def _set(root, path, value):
    if not path:
        return value
    node = root
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    return root


def m_tree(r, t):
    """Parse (safely), change the tree, dump: mutants that are still well-formed YAML."""
    try:
        root = yaml.safe_load(t)
    except yaml.YAMLError:
        return m_word(r, t)
    places = list(_walk(root))
    path, node = r.choice(places)
    op = r.random()
    if op < 0.45:
        root = _set(root, path, r.choice(VALUES))
    elif op < 0.65 and isinstance(node, dict) and node:
        del node[r.choice(list(node))]
    elif op < 0.85 and isinstance(node, dict):
        node[r.choice(KEYS)] = r.choice(VALUES)
    elif isinstance(node, list) and node:
        node.extend(node[: r.randrange(1, len(node) + 1)] * r.choice([1, 2, 10]))
    else:
        root = _set(root, path, r.choice(VALUES))
    return yaml.safe_dump(root, allow_unicode=r.random() < 0.5, default_flow_style=r.choice([None, True, False]))


MUTATORS = [m_delete_line, m_duplicate_line, m_swap_lines, m_indent, m_delete_char, m_insert_char, m_number,
            m_number, m_word, m_word, m_truncate, m_append, m_tree, m_tree, m_tree, m_tree]


def mutant(case: int) -> tuple:
    r = random.Random(SEED * 1_000_003 + case)
    src = r.choice(RECIPES)
    text = src.read_text(encoding="utf-8")
    ops = []
    for _ in range(r.choice([1, 1, 1, 1, 2, 3])):
        op = r.choice(MUTATORS)
        text = op(r, text) or text
        ops.append(op.__name__)
    return src.name, ops, text


# --- the test -----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fast_manifest():
    """The texture manifest, parsed once rather than three times a case."""
    import iriscompile.textures as textures
    import iriscompile.textures.library as library

    specs = textures.load_manifest()
    saved = (textures.load_manifest, library.load_manifest)
    textures.load_manifest = library.load_manifest = lambda *a, **k: specs
    yield
    textures.load_manifest, library.load_manifest = saved


def run_case(path: Path):
    """-> ('compiled', scene, sdl) or ('refused', diagnostics); anything else raises."""
    try:
        recipe = pipeline.load(str(path))
    except RecipeError as e:
        return "refused", e.diagnostics
    scene = pipeline.resolve(recipe, Options(exact=True, width=16, height=16, quality="draft"))
    return "compiled", scene, pipeline.emit(scene)


def test_fuzz_bundled_recipes(tmp_path, fast_manifest):
    stats = {"compiled": 0, "refused": 0}
    failures = []
    to_render = []
    for case in range(N_CASES):
        src, ops, text = mutant(case)
        path = tmp_path / f"case{case}.yaml"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        n_lines = text.count("\n") + 2
        try:
            result = run_case(path)
        except Exception:  # the bug this test exists to find
            failures.append(f"case {case} ({src}, {ops}): {traceback.format_exc(limit=-3)}")
            continue
        stats[result[0]] += 1
        if result[0] == "refused":
            for d in result[1]:
                if not (d.pos and d.pos.path == str(path) and 1 <= d.pos.line <= n_lines and d.pos.col >= 1
                        and d.message):
                    failures.append(f"case {case} ({src}, {ops}): unpositioned diagnostic {d}")
            continue
        _, scene, sdl = result
        try:
            _h.assert_sdl_clean(sdl, ("#system", "/etc/passwd", "#end"))
        except AssertionError as e:
            failures.append(f"case {case} ({src}, {ops}): unclean SDL: {e}")
        if len(scene.layers) <= MAX_RENDER_LAYERS and len(to_render) < N_RENDERS and case % 3 == 0:
            to_render.append((case, src, ops, path, scene, sdl))
        else:
            path.unlink()
    print(f"fuzz: {N_CASES} cases (seed {SEED}): {stats['compiled']} compiled, {stats['refused']} refused, "
          f"{len(failures)} failures; rendering {len(to_render)}")
    assert not failures, "\n".join(failures[:10])
    assert stats["compiled"] >= N_CASES // 20 and stats["refused"] >= N_CASES // 10, stats

    for case, src, ops, path, scene, sdl in to_render:
        out = tmp_path / f"case{case}.png"
        try:
            pipeline.render_scene(scene, sdl, str(out), width=16, height=16, threads=1, timeout=120)
        except Exception as e:
            failures.append(f"case {case} ({src}, {ops}): povray failed: {e}\n{path.read_text()[:2000]}")
            continue
        assert out.stat().st_size > 0
    assert not failures, "\n".join(failures)
    assert len(to_render) >= min(3, N_RENDERS)
