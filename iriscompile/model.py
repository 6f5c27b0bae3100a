"""The intermediate representation shared by every stage, as frozen dataclasses.

Two halves:
- the *Recipe* half is what the YAML said, validated, every node carrying its source `Pos`;
- the *Scene* half is what POV-Ray will see: mixed colours (linear RGB), texture files, cones in
  millimetres.  After `scene.resolve` nothing refers to YAML any more.

Lengths are millimetres everywhere in Python; `templates/` converts to scene units.
The eye axis is +z, pointing *into* the eye; the corneal apex is at z = 0 and the camera sits at
negative z (POV-Ray is left-handed: +x right, +y up as seen by the camera).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Tuple

RGB = Tuple[float, float, float]

COMPONENT_KINDS = ("stroma", "collarette", "sphincter", "limbus", "pupil")
STYLES = ("smeared", "dit-dot", "detail")
BASE_FAMILIES = ("blue", "green", "brown")
QUALITIES = ("draft", "preview", "final")
VIEWS = ("front", "oblique")
LIGHTINGS = ("studio", "flat", "camera")   # camera: an iris camera's two NIR LEDs beside the lens
SUBJECTS = ("eye", "prosthesis")   # what is rendered (--as): the living eye, or the ocularist's prosthesis
PMMA_IOR = 1.49           # the prosthesis's clear cap (polymethyl methacrylate)
TEAR_IOR = 1.336          # the tear film (the lids' tear meniscus)
MAX_GAZE_DEG = 35.0       # how far --gaze may turn the eye, either way on either axis
FRAME_MM = 16.0           # what the front view shows across: the iris and a rim of sclera
FRAME_RANGE_MM = (4.0, 200.0)   # `render: frame:` from a close-up to a face
UPPER_LID_RANGE_MM = (0.3, 8.0)  # `render: lids:` margin heights from the eye's centre as seen, + up,
LOWER_LID_RANGE_MM = (-8.0, -0.3)  # above and below the fissure's corners (at the centre's height)
LID_WIDTH_MM = 22.0              # the palpebral fissure, corner to corner: an adult's is 27-30 mm, but
                                 # there is no caruncle or canthus yet, so it ends on the eyeball (23 mm)
# `render: lids:` lashes: (lowest, highest, default) of each key, read by the recipe and catalog checkers.
# Upper lids carry 90-160 lashes over a 25-30 mm margin in 2-3 rows (about 4-5 per mm), 8-12 mm
# long; the lower lid about half as many, about 0.6 as long (LOWER_LASHES in compiler/scene.py).
LASH_RANGES = {
    "lashes": (0.0, 10.0, 4.0),          # lashes per mm of the upper margin; 0: none
    "lash_length": (1.0, 14.0, 8.0),     # mm, the upper lid's longest (the middle's)
    "lash_curl": (0.0, 120.0, 45.0),     # degrees each lash turns away from the eye, root to tip
}
# `sensor:` values: (lowest, highest, whole number, unit), read by the recipe and the catalog checkers
SENSOR_RANGES = {
    "defocus": (0.0, 64.0, False, "px"), "motion_length": (0.0, 64.0, False, "px"),
    "motion_angle": (-180.0, 180.0, False, "degrees"), "gain": (0.05, 20.0, False, "x"),
    "black": (0.0, 0.5, False, "share of full scale"),
    "photons": (0.0, 1e7, False, "electrons"), "read_noise": (0.0, 1000.0, False, "electrons"),
    "jpeg": (0, 100, True, "quality"), "seed": (0, 2**31 - 1, True, ""),
}
# `geometry:` an off-centre and out-of-round pupil: pupil_offset's x (nasal) and y (superior), mm, and
# pupil_ellipticity, 1 - minor/major; read by the recipe and the catalog checkers (the catalog's axes
# pupil_offset_x, pupil_offset_y, pupil_ellipticity)
PUPIL_OFFSET_RANGE_MM = (-1.0, 1.0)
PUPIL_ELLIPTICITY_RANGE = (0.0, 0.3)
SCLERA_SPAN_MM = 11.5     # the sclera vessel map spans the sclera's front disc of this radius


@dataclass(frozen=True)
class Pos:
    """Where a recipe node starts: 1-based line and column."""
    path: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}"


# ---------------------------------------------------------------------------------------------
# Recipe: what the user wrote


@dataclass(frozen=True)
class Paint:
    name: str
    srgb: RGB            # sRGB-encoded, 0..1, as a colour chart gives it
    nir: float           # near-infrared reflectance 0..1 (for the NIR render)
    description: str = ""
    pos: Optional[Pos] = None


@dataclass(frozen=True)
class ColourSpec:
    """One paint, or two paints mixed in HSL: `ratio` is the share of the second paint."""
    paints: Tuple[str, ...]
    ratio: float
    pos: Pos


@dataclass(frozen=True)
class ComponentSpec:
    """One painted component of a layer: a component kind (the style picks a library texture),
    a library texture by name, or a user texture file (relative to the recipe)."""
    kind: Optional[str]
    texture: Optional[str]
    file: Optional[str]
    rotate: Optional[float]       # degrees about the eye axis; None = derived from the seed
    pos: Pos


@dataclass(frozen=True)
class LayerSpec:
    number: int                   # 1-based, bottom to top, after `repeat` expansion
    name: str
    components: Tuple[ComponentSpec, ...]
    colour: ColourSpec
    opacity: float                # scales the opacity map
    enabled: bool
    note: str
    style: Optional[str]          # overrides the recipe's style for this layer
    seed: int                     # per-layer seed (recipe seed, layer number, repeat copy)
    pos: Pos


@dataclass(frozen=True)
class BaseSpec:
    texture: Optional[str]
    family: str
    colour: ColourSpec
    under: Optional[ColourSpec]   # the iris button beneath the base paint (black by default)
    pos: Pos


@dataclass(frozen=True)
class Profile:
    """A 2D cross section: (distance along the axis, radius) points in mm, paper section 3.1."""
    sclera: Tuple[Tuple[float, float], ...]
    cornea_front: Tuple[Tuple[float, float], ...]
    cornea_back: Tuple[Tuple[float, float], ...]
    iris: Tuple[Tuple[float, float], ...]       # base layer, pupil margin first, root last
    pos: Optional[Pos] = None


@dataclass(frozen=True)
class GeometrySpec:
    iris_diameter: float = 12.0
    pupil_diameter: float = 4.0
    layer_spacing: float = 0.005
    cornea_ior: float = 1.376
    limbus_width: float = 0.8
    limbus_softness: float = 0.5
    segment_length: float = 0.1       # length of each traced segment of the default profile
    sclera_radius: float = 11.5
    cornea_radius: float = 7.8
    sphere_distance: float = 4.7
    cornea_thickness: float = 0.55
    iris_rise: float = 0.4            # how far the pupillary margin sits in front of the root
    profile: Optional[Profile] = None
    aqueous_ior: Optional[float] = None   # None: the cornea's ior fills the anterior chamber too
    reference_pupil_diameter: float = 4.0 # the pupil the painting is laid at (dilation.py)
    pupil_offset: Tuple[float, float] = (0.0, 0.0)   # mm, +x nasal, +y up (superior)
    pupil_ellipticity: float = 0.0    # 1 - minor/major axis; the horizontal axis is the longer
    eye: str = "right"                # which eye: sets which way is nasal


@dataclass(frozen=True)
class RenderSpec:
    width: int = 400
    height: int = 400
    quality: str = "final"
    view: str = "front"
    lighting: str = "studio"
    cornea: bool = True
    as_: str = "eye"                  # `as:` eye | prosthesis (SUBJECTS); --as overrides
    gaze: Tuple[float, float] = (0.0, 0.0)   # `gaze: [yaw, pitch]` degrees, as --gaze (which overrides it)
    frame: Optional[float] = None     # `frame:` mm the image shows across its shorter side (FRAME_MM)
    lids: Optional["LidsSpec"] = None   # `lids: {upper, lower, ...}`: the lid margins' heights (mm), lashes


@dataclass(frozen=True)
class LidsSpec:
    """`render: lids:` the margins' heights at the middle (mm from the eye's centre as seen, + up)
    and the lashes on them (LASH_RANGES)."""
    upper: float
    lower: float
    lashes: float = LASH_RANGES["lashes"][2]
    lash_length: float = LASH_RANGES["lash_length"][2]
    lash_curl: float = LASH_RANGES["lash_curl"][2]


@dataclass(frozen=True)
class SensorSpec:
    """`sensor:`: what an iris camera's optics and sensor do to the rendered picture, applied after
    the render (catalog/sensor.py), in the order light meets them. Every default is "no fault"."""
    defocus: float = 0.0          # circle of confusion, diameter in px (a disc kernel)
    motion_length: float = 0.0    # motion blur, px the image moves during the exposure
    motion_angle: float = 0.0     # its direction, degrees from +x (image right) towards +y (down)
    gain: float = 1.0             # exposure: the linear signal times this, clipped at full scale
    black: float = 0.0            # flare and black level: added to the linear signal (share of full scale)
    photons: float = 0.0          # full well: photo-electrons at full scale (Poisson shot noise); 0 none
    read_noise: float = 0.0       # Gaussian read noise, electrons rms (needs photons)
    jpeg: int = 0                 # JPEG quality 1-100 the image went through; 0 none
    seed: int = 0                 # the noise's own seed (a catalog draws one per item)


@dataclass(frozen=True)
class Recipe:
    path: str
    name: str
    description: str
    seed: int
    style: str
    palette: Tuple[Paint, ...]
    base: BaseSpec
    layers: Tuple[LayerSpec, ...]
    geometry: GeometrySpec
    render: RenderSpec
    sclera_colour: Optional[ColourSpec] = None
    patterns: str = "library"     # "seeded": every library texture generated afresh from its layer's seed
    mixing: str = "hsl"           # how a layer's `mix:` of two paints becomes its colour (colour/paint.MIXING_MODELS)
    sensor: Optional[SensorSpec] = None   # `sensor:` faults after the render (catalog builds apply them)
    identity: Optional[str] = None   # whose eye, with patterns: seeded: the eye is this name and the seed (textures/identity.py)

    def paint(self, name: str) -> Paint:
        for p in self.palette:
            if p.name == name:
                return p
        raise KeyError(name)


# ---------------------------------------------------------------------------------------------
# Scene: what POV-Ray sees


@dataclass(frozen=True)
class PupilShape:
    """The rendered pupil and the painting's reference pupil (dilation.py), in mm, scene axes
    (+x to the right of the image, +y up): a centred ellipse of the round pupil's area."""
    radius: float                     # of the round pupil of the same area
    reference_radius: float           # the pupil the painting is laid at
    iris_radius: float                # the root: the tissue is fixed there
    centre: Tuple[float, float] = (0.0, 0.0)
    ellipticity: float = 0.0

    @property
    def is_round_centred(self) -> bool:
        return self.centre == (0.0, 0.0) and self.ellipticity == 0.0

    @property
    def is_identity(self) -> bool:
        """The painting is seen as painted: nothing moves."""
        return self.is_round_centred and self.radius == self.reference_radius


@dataclass(frozen=True)
class Cone:
    """A frustum of a right circular cone on the eye axis (POV-Ray `cone { ... open }`)."""
    z0: float
    r0: float
    z1: float
    r1: float


@dataclass(frozen=True)
class SphereZone:
    """The part of a sphere centred on the eye axis between two planes z0 <= z <= z1 (POV-Ray
    `sphere` clipped by two planes): a smooth surface of revolution where a chain of cones would
    show its facets (stepped shading on the sclera, rings in the cornea's catch-lights)."""
    centre_z: float
    radius: float
    z0: float
    z1: float


@dataclass(frozen=True)
class Mask:
    """An opacity map placed on the iris disc: image file name (found on the library path),
    rotation about the axis in degrees."""
    file: str
    rotate: float
    source: str = ""              # the library/user file it was filtered from (resolution.py)
    pattern_seed: Optional[int] = None   # generate this library texture with another seed (patterns: seeded)
    eye_seed: Optional[int] = None       # with pattern_seed: the eye whose traits it takes (textures/identity.py)


@dataclass(frozen=True)
class PaintedLayer:
    """One painted layer as a cone: equation (1) for what the camera sees, (2) for shadows."""
    number: int
    label: str
    cones: Tuple[Cone, ...]       # the iris profile, moved forward by number x spacing
    masks: Tuple[Mask, ...]       # one or two components; combined as 1-(1-a)(1-b)
    colour: RGB                   # linear RGB
    nir: float
    opacity: float


@dataclass(frozen=True)
class BaseLayer:
    cones: Tuple[Cone, ...]
    mask: Mask
    colour: RGB
    under: RGB
    nir: float
    under_nir: float


@dataclass(frozen=True)
class CompositeLayer:
    """Several painted layers pre-composited in 2D into one cone (the optimised scene):
    `image` is RGBA colour (straight alpha), `shadow` the RGB shadow filter of equation (2)."""
    label: str
    cones: Tuple[Cone, ...]
    image: str
    shadow: str
    first: int
    last: int
    sources: Tuple[str, ...] = ()   # the maps composited into it (store.record: what a build read)
    numbers: Tuple[int, ...] = ()   # the painted layers composited into it (not first..last: --without)


@dataclass(frozen=True)
class Camera:
    location: Tuple[float, float, float]
    look_at: Tuple[float, float, float]
    angle: float                  # horizontal field of view, degrees
    width: int
    height: int
    sky: Tuple[float, float, float] = (0.0, 1.0, 0.0)   # the camera's up; turned with a gaze


@dataclass(frozen=True)
class Light:
    location: Tuple[float, float, float]
    colour: RGB
    size: float                   # area light edge in mm; 0 = point light
    samples: int
    panel: bool = True            # an emissive disc where the light is, for a corneal catch-light


@dataclass(frozen=True)
class Lids:
    """The eyelids and the skin round them (templates/iriscompile.inc IC_Lids), in the eye's frame
    (mm): a spherical shell about the eye's centre, just clear of the cornea, and a slab of skin
    beyond it, cut through along the head's axis by the palpebral fissure: the intersection of two
    discs, the upper margin's (centre `upper_centre` y, radius `upper_radius`) and the lower's.
    `turn` is the head's turn as the eye sees it (the gaze's inverse: yaw, pitch degrees)."""
    centre_z: float
    inner: float
    outer: float
    face_z: float
    upper_centre: float
    upper_radius: float
    lower_centre: float
    lower_radius: float
    turn: Tuple[float, float]
    colour: RGB
    seed: int
    upper: float                  # the margins' heights at the middle, as rendered (mm, + up)
    lower: float
    # the lashes (IC_Lashes): each a polyline of points in the same frame as the lids, root first,
    # drawn as cones tapering from lash_radii[0] at the root to lash_radii[1] at the tip
    lashes: Tuple[Tuple[Tuple[float, float, float], ...], ...] = ()
    lash_radii: Tuple[float, float] = (0.0, 0.0)
    lash_colour: RGB = (0.0, 0.0, 0.0)
    # the caruncle at the inner corner (IC_Caruncle): an ellipsoid's centre and semi-axes (mm)
    caruncle: Tuple[Tuple[float, float, float], Tuple[float, float, float]] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    caruncle_colour: RGB = (0.0, 0.0, 0.0)
    # the tear meniscus along each margin (IC_TearMeniscus): points where the lid meets the eye, a
    # radius, and the thickness of its clear shell of tears
    meniscus: Tuple[Tuple[Tuple[float, float, float], ...], ...] = ()
    meniscus_radius: float = 0.0
    meniscus_shell: float = 0.0


@dataclass(frozen=True)
class Scene:
    name: str
    source_hash: str
    camera: Camera
    lights: Tuple[Light, ...]
    sclera: Tuple[Cone, ...]
    sclera_colour: RGB
    sclera_vessels: Optional[str]
    cornea_front: Tuple[Cone, ...]
    chamber_back: Tuple[Cone, ...]      # the anterior chamber's back face, just above the top paint
    chamber_rim: Tuple[Cone, ...]       # joins the corneal front to it at the limbus
    cornea_ior: float
    aqueous: Optional[Tuple[Tuple[Cone, ...], Tuple[Cone, ...], Tuple[Cone, ...]]]  # front, back, rim
    aqueous_ior: float
    pupil_backstop: Tuple[Cone, ...]    # the posterior pigment epithelium: black behind the pupil
    show_cornea: bool
    base: BaseLayer
    layers: Tuple[PaintedLayer, ...]
    composites: Tuple[CompositeLayer, ...]   # empty in the exact scene
    limbus: Tuple[Cone, ...]          # inside the chamber parallel to the layers, then up to the sclera
    limbus_colour: RGB
    limbus_inner: float
    limbus_outer: float
    limbus_softness: float
    pupil_margin: Cone
    pupil_margin_mask: Optional[str]    # the margin's ramp as a map (the pupil's own shape)
    pupil: PupilShape
    iris_radius: float
    quality: str
    lighting: str
    view: str
    antialias: float              # 0 = off
    max_trace_level: int
    nir: bool = False
    label_render: bool = False
    search_path: Tuple[str, ...] = field(default_factory=tuple)
    base_in_composite: bool = False          # optimised: the base is part of the bottom composite
    maps_warped: bool = False                # the maps already show the pupil's deformation (pupilmaps.py)
    pupil_hole_mask: Optional[str] = None    # 1 on the iris, 0 in a pupil that is not round and centred
    prosthesis: bool = False                 # the ocularist's prosthesis: PMMA cap and shell, painted pupil
    # The same sclera and corneal front as smooth spheres (the default profile's, geometry.py);
    # None for a recipe's own profile, whose points are drawn as the cones above.
    sclera_sphere: Optional[SphereZone] = None
    cornea_sphere: Optional[SphereZone] = None
    gaze: Tuple[float, float] = (0.0, 0.0)   # the eye turned (yaw, pitch) degrees (Options.gaze)
    lids: Optional[Lids] = None              # `render: lids:` the eyelids and skin round the eye

    @property
    def painted_layers(self) -> int:
        """How many painted layers the scene shows: its own cones, or those inside its composites."""
        return len(self.layers) + sum(len(c.numbers) for c in self.composites)

    @property
    def pupil_radius(self) -> float:
        """The rendered pupil's radius (of the round pupil of the same area)."""
        return self.pupil.radius


@dataclass(frozen=True)
class Selection:
    """Which painted layers to keep, without editing the recipe (`--only`, `--without`, `--solo`).
    Layer numbers are 1-based; the base layer is always kept."""
    only: Optional[Tuple[int, ...]] = None
    without: Tuple[int, ...] = ()
    solo: Optional[int] = None
    upto: Optional[int] = None        # keep layers 1..upto (progression frames)

    def keeps(self, number: int) -> bool:
        if self.solo is not None:
            return number == self.solo
        if self.upto is not None and number > self.upto:
            return False
        if self.only is not None and number not in self.only:
            return False
        return number not in self.without


@dataclass(frozen=True)
class Options:
    """Command-line choices that override the recipe's render settings."""
    width: Optional[int] = None
    height: Optional[int] = None
    quality: Optional[str] = None
    view: Optional[str] = None
    lighting: Optional[str] = None
    cornea: Optional[bool] = None
    exact: bool = False               # every layer its own cone (the reference), no 2D pre-compositing
    nir: bool = False                 # near-infrared-like grey render
    label: bool = False               # flat label colours for ground truth
    antialias: Optional[float] = None # override the quality preset's antialiasing threshold (0 = off)
    match_textures: bool = True       # filter opacity maps down to what the output shows (resolution.py)
    pupil_diameter: Optional[float] = None   # the rendered pupil (--pupil); the recipe's otherwise
    warp_maps: bool = True            # exact scene: maps resampled through the pupil's deformation for
                                      # POV-Ray (pupilmaps.py); flatten reads them through it directly
    selection: Selection = Selection()
    as_: Optional[str] = None         # --as: "eye" (living) or "prosthesis" (scene.resolve says what
                                      # differs); None: the recipe's render.as
    gaze: Tuple[float, float] = (0.0, 0.0)   # --gaze: degrees the eye is turned about its centre, yaw
                                      # (+: towards the image's right) and pitch (+: up); the camera and
                                      # the lights stay where the view puts them (scene._gazed)
