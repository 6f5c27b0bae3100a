// iriscompile.inc - the eye, its painted iris layers, cornea, lights.
//
// Everything in these macros is in millimetres; the scene wraps the eye in `scale IC_Unit`
// (1 POV-Ray unit = 10 um) because POV-Ray ignores surfaces closer than 1e-4 units to a ray's start
// (1e-3 for shadow rays) and painted layers are only a few micrometres apart.
// The eye axis is +z, pointing into the eye; the corneal apex is at the origin.
//
// The paint model (paper, section 3.3):
//   (1) what the camera sees through a layer:  R  = (1 - a) T + a C L
//   (2) what a shadow ray keeps through it:    L' = (1 - a) C L
// POV-Ray has no single material that does both, so every painted layer is two copies of one cone:
//   - a visible copy, `no_shadow`, whose pigment is rgbt <C, 1-a>: transmit 1-a gives exactly (1);
//   - a shadow copy, `no_image no_reflection`, whose pigment is rgbf <C, 1-a>: filter 1-a gives
//     (1-a) C L for shadow rays, which is (2). The paper applies (2) where a shadow ray "intersects
//     a semi-transparent texture": where there is paint. A texel with no paint at all (a = 0) is clear
//     varnish and passes the light untouched; without that, every layer would tint the whole iris by
//     its colour C and a 50-layer stack would be black (C^50). Between the two, paint thinner than
//     IC_PaintThreshold filters in proportion: a cliff at the faintest paint would give every blurred
//     edge a hard dark footprint on the layers below.
// `a` is the layer's opacity map (an image_pattern, read linear) times the layer's opacity.

#ifndef (IC_Unit)
  #declare IC_Unit = 100;        // scene units per millimetre
#end
#ifndef (IC_IrisRadius)
  #declare IC_IrisRadius = 6;    // the opacity maps span the iris disc: image edge = iris root
#end
#ifndef (IC_Ambient)
  #declare IC_Ambient = 0;       // equation (1) has no ambient term
#end

// Paint is matte: a highlight would shine through fully transparent texels (specular is not
// reduced by transmit), so layers carry no specular at all.
// Paint at least this dense filters shadow rays by equation (2) exactly; thinner paint filters them
// in proportion, down to clear varnish (a = 0), which passes them untouched (see IC_ShadowMap).
// The scene declares it (sdl.py writes composite.PAINT_THRESHOLD, the one source of it).
#ifndef (IC_PaintThreshold)
  #error "declare IC_PaintThreshold before including iriscompile.inc (iriscompile writes it into every scene)"
#end

#declare IC_PaintFinish = finish { ambient IC_Ambient diffuse 1 specular 0 phong 0 }

// -- shapes -------------------------------------------------------------------------------------

// A surface of revolution: Cones is an array of {z0, r0, z1, r1} frustums (mm), one per profile segment.
#macro IC_Revolution(Cones)
  #if (dimension_size(Cones, 1) = 1)
    cone { <0, 0, Cones[0][0]>, Cones[0][1], <0, 0, Cones[0][2]>, Cones[0][3] open }
  #else
    union {
      #local I = 0;
      #while (I < dimension_size(Cones, 1))
        cone { <0, 0, Cones[I][0]>, Cones[I][1], <0, 0, Cones[I][2]>, Cones[I][3] open }
        #local I = I + 1;
      #end
    }
  #end
#end

// A zone of a sphere centred on the axis, Z0 <= z <= Z1 (mm): the default profile's sclera and
// corneal front. Its normals are smooth, where a chain of cones shows its facets: stepped bands in
// the sclera's shading and concentric rings in the cornea's catch-lights (a cone 0.1 mm long turns
// the normal by 0.7 degrees, its reflection by 1.5, against a highlight ~5 degrees wide).
// Clipped, it is an open surface, as the cones it stands for.
#macro IC_SphereZone(Centre, Radius, Z0, Z1)
  sphere { <0, 0, Centre>, Radius clipped_by { intersection { plane { -z, -Z0 } plane { z, Z1 } } } }
#end

// -- opacity maps --------------------------------------------------------------------------------

// An opacity map laid on the iris disc as a function of (x, y, z), for combining two maps.
#macro IC_MaskFunction(File, Rotation)
  function {
    pattern {
      image_pattern { png File interpolate 2 once }
      translate <-0.5, -0.5, 0>
      scale 2 * IC_IrisRadius
      rotate z * Rotation
    }
  }
#end

// -- painted layers ------------------------------------------------------------------------------

// The colour maps of the two copies of a painted surface, for a pattern whose value m (0..1) is the
// paint density; Opacity scales it (a = Opacity * m); C is the paint (linear rgb).
// Visible copy: rgbt <C, 1 - a>, equation (1).
#macro IC_VisibleMap(C, Opacity)
  color_map { [0 rgbt <C.red, C.green, C.blue, 1>] [1 rgbt <C.red, C.green, C.blue, 1 - Opacity>] }
#end
// Shadow copy: where there is paint (a >= IC_PaintThreshold) the shadow ray keeps (1 - a) C,
// equation (2); clear varnish (a = 0) passes it untouched; between them a linear ramp.
#macro IC_ShadowMap(C, Opacity)
  #local Knee = IC_PaintThreshold / max(Opacity, 1e-6);   // the knee as a mask value m
  #if (Knee < 1)
    color_map { [0 rgbf <1, 1, 1, 1>]
                [Knee rgbf <C.red, C.green, C.blue, 1 - IC_PaintThreshold>]
                [1 rgbf <C.red, C.green, C.blue, 1 - Opacity>] }
  #else
    // Paint this thin never reaches the knee: at full density it is 1/Knee of the way to C.
    #local Tint = <1, 1, 1> - (<1, 1, 1> - <C.red, C.green, C.blue>) / Knee;
    color_map { [0 rgbf <1, 1, 1, 1>] [1 rgbf <Tint.x, Tint.y, Tint.z, 1 - Opacity>] }
  #end
#end

// A painted surface whose density is a function of (x, y, z): the visible and the shadow copy.
#macro IC_PaintedSurface(Shape, Density, Colour, Opacity)
  #local C = color Colour;
  object { Shape
    texture { pigment { function { Density(x, y, z) } IC_VisibleMap(C, Opacity) } finish { IC_PaintFinish } }
    no_shadow }
  object { Shape
    texture { pigment { function { Density(x, y, z) } IC_ShadowMap(C, Opacity) } finish { IC_PaintFinish } }
    no_image no_reflection }
#end

// The same for a surface painted through one opacity map (an image_pattern is cheaper than a function).
#macro IC_PaintedMask(Shape, File, Rotation, Colour, Opacity)
  #local C = color Colour;
  object { Shape
    texture { pigment { IC_MaskPattern(File, Rotation) IC_VisibleMap(C, Opacity) } finish { IC_PaintFinish } }
    no_shadow }
  object { Shape
    texture { pigment { IC_MaskPattern(File, Rotation) IC_ShadowMap(C, Opacity) } finish { IC_PaintFinish } }
    no_image no_reflection }
#end

// An opacity map as a pattern on the iris disc (image_pattern reads a grey PNG linearly; `once`
// keeps it from tiling).
#macro IC_MaskPattern(File, Rotation)
  image_pattern { png File interpolate 2 once }
  translate <-0.5, -0.5, 0>
  scale 2 * IC_IrisRadius
  rotate z * Rotation
#end

// One painted layer with one component (Mask2 = "") or two (combined as 1-(1-a)(1-b): the same paint
// laid twice), its paint colour and its opacity scale. One component is a plain image_pattern;
// two need a function, which costs more to evaluate.
#macro IC_PaintedLayer(Cones, Mask1, Rotation1, Mask2, Rotation2, Colour, Opacity)
  #if (strlen(Mask2) > 0)
    #local M1 = IC_MaskFunction(Mask1, Rotation1)
    #local M2 = IC_MaskFunction(Mask2, Rotation2)
    IC_PaintedSurface(IC_Revolution(Cones), function { 1 - (1 - M1(x, y, z)) * (1 - M2(x, y, z)) }, Colour, Opacity)
  #else
    IC_PaintedMask(IC_Revolution(Cones), Mask1, Rotation1, Colour, Opacity)
  #end
#end

// The base layer: opaque, painted on the black iris button: mix(Under, Colour, map).
#macro IC_BaseLayer(Cones, Mask, Rotation, Colour, Under)
  object {
    IC_Revolution(Cones)
    texture {
      pigment { IC_MaskPattern(Mask, Rotation) color_map { [0 color Under] [1 color Colour] } }
      finish { IC_PaintFinish }
    }
  }
#end

// A pre-composited group of layers (the optimised scene, iriscompile/eye/depthgroups.py): Image is the
// group's equation (1) result as premultiplied RGBA (alpha = 1 - what the group lets through),
// Shadow the RGB product of its equation (2) factors, used as a filter by shadow rays only.
#macro IC_CompositeLayer(Cones, Image, Shadow)
  #local S = IC_Revolution(Cones)
  object {
    S
    texture {
      pigment { image_map { png Image gamma 1.0 premultiplied on interpolate 2 once }
                translate <-0.5, -0.5, 0> scale 2 * IC_IrisRadius }
      finish { IC_PaintFinish }
    }
    no_shadow
  }
  object {
    S
    texture {
      pigment { image_map { png Shadow gamma 1.0 interpolate 2 once filter all 1 }
                translate <-0.5, -0.5, 0> scale 2 * IC_IrisRadius }
      finish { IC_PaintFinish }
    }
    no_image
    no_reflection
  }
#end

// A radial ramp of opacity: 0 at radius R0, 1 at radius R1 (or the reverse when R1 < R0).
#declare IC_Ramp = function(R0, R1, X, Y) { min(1, max(0, (sqrt(X * X + Y * Y) - R0) / (R1 - R0))) }

// The limbus (paper 3.3): small cones just above the top-most layer that blend the iris into the
// sclera, transparent at the radius RampStart and opaque at ROuter, where they meet the sclera
// (composite.limbus_ramp_start computes RampStart from the recipe's limbus_softness).
#macro IC_Limbus(Cones, RampStart, ROuter, Colour)
  IC_PaintedSurface(IC_Revolution(Cones), function { IC_Ramp(RampStart, ROuter, x, y) }, Colour, 1)
#end

// The pupillary margin, softened the same way: opaque black at the pupil edge, clear outwards.
#macro IC_PupilMargin(Cone1, RPupil, Width)
  IC_PaintedSurface(IC_Revolution(Cone1), function { IC_Ramp(RPupil + Width, RPupil, x, y) }, rgb 0, 1)
#end

// The same for an off-centre or elliptical pupil: the ramp comes as a map in the pupil's own shape.
#macro IC_PupilMarginMap(Cone1, Mask)
  IC_PaintedMask(IC_Revolution(Cone1), Mask, 0, rgb 0, 1)
#end

// -- the rest of the eye ---------------------------------------------------------------------------

// The sclera's paint: its colour, with blood vessels (or a prosthesis's silk fibres) from a density
// map that spans its front disc (radius SpanRadius), projected along the axis.
#macro IC_ScleraPigment(Colour, Vessels, SpanRadius, VesselColour)
  #if (strlen(Vessels) > 0)
    pigment { image_pattern { png Vessels interpolate 2 once } translate <-0.5, -0.5, 0> scale 2 * SpanRadius
              color_map { [0 color Colour] [1 color VesselColour] } }
  #else
    pigment { color Colour }
  #end
#end

// Seen from inside, the front of the sclera (up to the iris root, where a ray slips past the
// cornea's edge) is as white as outside; further back the inside of the eye is dark, which is
// what the pupil shows. From z = InsideDark on it darkens to black.
#macro IC_ScleraInside(Colour, InsideDark)
  interior_texture {
    pigment { gradient z color_map { [0 color Colour] [1 rgb 0] } scale 1.5 translate z * InsideDark }
    finish { ambient 0 diffuse 0.9 }
  }
#end

// The sclera: opaque, wet (a small highlight), with its blood vessels. Surface is its shape
// (IC_Sclera_Surface: a smooth IC_SphereZone, or IC_Revolution of a custom profile's cones).
#macro IC_Sclera(Surface, Colour, Vessels, SpanRadius, VesselColour, InsideDark)
  object {
    Surface
    texture {
      IC_ScleraPigment(Colour, Vessels, SpanRadius, VesselColour)
      finish { ambient IC_Ambient diffuse 0.9 specular 0.25 roughness 0.02 }
    }
    IC_ScleraInside(Colour, InsideDark)
  }
#end

// A prosthesis's sclera: a white PMMA shell, matte, its veins (silk fibres laid by the ocularist)
// sealed under a layer of clear PMMA, polished: a second, clear texture over the paint whose sharp
// highlight and weak, grazing-angle reflection are the clear coat's (no tear film, no wet sheen).
#macro IC_ProsthesisSclera(Surface, Colour, Vessels, SpanRadius, VesselColour, InsideDark)
  object {
    Surface
    texture {
      IC_ScleraPigment(Colour, Vessels, SpanRadius, VesselColour)
      finish { ambient IC_Ambient diffuse 0.85 specular 0 }
    }
    texture {
      pigment { rgbf <1, 1, 1, 1> }
      finish { ambient 0 diffuse 0 specular 0.6 roughness 0.003 reflection { 0.04, 0.25 falloff 3 } }
    }
    IC_ScleraInside(Colour, InsideDark)
  }
#end


// The anterior chamber: the cornea and the aqueous humour as one closed dielectric (front, the
// back face just above the paint, and the rim that joins them at the limbus), with one interior,
// so camera rays reach the paint through it (an interior on each cone would leave the back face
// unrefracted). A thin shell over air would undo the front's power at its back face; filled, the
// chamber magnifies the iris as a real eye does. The paint lies outside it, in the thin gap under
// its back face: open surfaces inside a closed dielectric corrupt POV-Ray's list of media.
// Only the front face reflects (the tear film's catch-lights): with a reflecting back face, rays
// bounce inside to max_trace_level, each bounce a few percent, for no visible change.
// Front is the corneal front's shape (IC_Cornea_Surface, smooth: its catch-lights show no rings);
// Back and Rim are cone arrays.
#macro IC_Cornea(Front, Back, Rim, Ior)
  #local Clear = pigment { rgbf <1, 1, 1, 1> }
  union {
    object { Front
      texture { pigment { Clear }
        finish { ambient 0 diffuse 0 specular 0.8 roughness 0.0015 reflection { 0, 1 fresnel on } conserve_energy } } }
    object { IC_Revolution(Back) texture { pigment { Clear } finish { ambient 0 diffuse 0 } } }
    object { IC_Revolution(Rim) texture { pigment { Clear } finish { ambient 0 diffuse 0 } } }
    interior { ior Ior }
    // Clear (filter 1) to shadow rays, which POV-Ray never refracts: no_shadow gives the same light
    // (pixel-identical renders) and spares every shadow ray from the iris the chamber's surfaces.
    no_shadow
  }
#end

// The aqueous humour with an index of its own (geometry.aqueous_ior), nested inside the chamber:
// from the cornea's back face to a little in front of the chamber's back face.
#macro IC_Aqueous(Front, Back, Rim, Ior)
  union {
    object { IC_Revolution(Front) }
    object { IC_Revolution(Back) }
    object { IC_Revolution(Rim) }
    texture { pigment { rgbf <1, 1, 1, 1> } finish { ambient 0 diffuse 0 } }
    interior { ior Ior }
    no_shadow      // clear to shadow rays, as the chamber is
  }
#end

// Behind the pupil: the posterior pigment epithelium, black, absorbing every ray (no diffuse, no
// highlight, no reflection), closed across the pupil just behind the base layer.
#macro IC_PupilBackstop(Cones)
  object {
    IC_Revolution(Cones)
    texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 specular 0 phong 0 reflection 0 } }
    no_shadow
  }
#end

// -- lights and surroundings -------------------------------------------------------------------------

// Location in mm; Size 0 = point light, else a square area light of Size mm with N x N samples
// (N = 1: a point light at its centre; the panel keeps its Size). Not jittered (jitter is not
// reproducible with two threads). Adaptive 0: the four corners first, more samples only where they
// differ (a penumbra, or paint above the point that filters the corners differently); adaptive 1
// would always trace the 3 x 3 grid. A visible emissive panel stands where the light is, so the
// cornea reflects a catch-light.
#macro IC_Light(Location, Colour, Size, N, Panel)
  light_source {
    Location * IC_Unit
    color Colour
    #if (Size > 0 & N > 1)
      area_light <Size * IC_Unit, 0, 0>, <0, Size * IC_Unit, 0>, N, N
      adaptive 0
      circular
      orient
    #end
  }
  #if (Panel)
    disc {
      Location * IC_Unit, -Location, max(Size, 8) * 0.5 * IC_Unit
      texture { pigment { color Colour } finish { ambient 0 diffuse 0 emission 1 } }
      no_shadow
    }
  #end
#end

// A dim studio around the eye for the cornea to reflect.
#macro IC_Environment()
  sky_sphere {
    pigment {
      gradient y
      color_map { [0 rgb <0.015, 0.014, 0.013>] [0.5 rgb <0.05, 0.05, 0.055>] [1 rgb <0.12, 0.12, 0.13>] }
      translate -0.5 * y
      scale 2
    }
  }
#end

// The eyelids and the skin round the eye (model.Lids, scene._lids), in millimetres in the eye's frame:
// a spherical shell about the eye's centre <0, 0, C>, from radius Inner (just outside the corneal
// apex) to Outer, in front of the plane z = FaceZ, and beyond it a slab of skin with a hole where the
// shell meets it; both cut through along z by the palpebral fissure, the intersection of the upper
// margin's disc (centre y UpY, radius UpR) and the lower margin's. The lids belong to the head: the
// eye's gaze turns them the other way about the eye's centre, as it turns the camera (scene._gazed:
// a yaw of Yaw is POV-Ray's rotate y*Yaw, a pitch of Pitch is rotate -x*Pitch).
#macro IC_LidsShape(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
  difference {
    union {
      intersection {
        sphere { <0, 0, C>, Outer }
        sphere { <0, 0, C>, Inner inverse }
        plane { z, FaceZ }
      }
      difference {
        box { <-60, -60, FaceZ>, <60, 60, FaceZ + 3> }
        sphere { <0, 0, C>, Outer }
      }
    }
    intersection {
      cylinder { <0, UpY, -40>, <0, UpY, 40>, UpR }
      cylinder { <0, LoY, -40>, <0, LoY, 40>, LoR }
    }
    translate -C * z
    rotate y * Yaw
    rotate -x * Pitch
    translate C * z
  }
#end

// The lashes (compiler/scene.py _lashes computes them): Points[lash][k] the polyline of each, root
// first, in the lids' frame, turned with the lids (IC_LidsShape's last four lines). Each segment a
// cone, its radius tapering from R0 at the root to R1 at the tip; no spheres at the joints (the
// bends are a few degrees: the gaps are far below a pixel).
#macro IC_LashesShape(Points, R0, R1, C, Yaw, Pitch)
  #local N = dimension_size(Points, 1);
  #local K = dimension_size(Points, 2) - 1;
  union {
    #local I = 0;
    #while (I < N)
      #local J = 0;
      #while (J < K)
        cone { Points[I][J], R0 + (R1 - R0) * J / K, Points[I][J + 1], R0 + (R1 - R0) * (J + 1) / K }
        #local J = J + 1;
      #end
      #local I = I + 1;
    #end
    translate -C * z
    rotate y * Yaw
    rotate -x * Pitch
    translate C * z
  }
#end

// Hair: dark, with a narrow sheen. No shadows: a point light's hard shadow of every lash drew a
// second, paler lash on the lid beside each one (the NIR illuminators sit beside the lens, where the
// shadows fall behind the lashes).
#macro IC_Lashes(Points, R0, R1, C, Yaw, Pitch, Colour)
  object {
    IC_LashesShape(Points, R0, R1, C, Yaw, Pitch)
    texture {
      pigment { color Colour }
      finish { ambient IC_Ambient diffuse 0.8 specular 0.1 roughness 0.02 }
    }
    no_shadow
  }
#end

// The caruncle (compiler/scene.py _caruncle): an ellipsoid in the fissure's inner corner, turned
// with the lids.
#macro IC_CaruncleShape(Centre, Radii, C, Yaw, Pitch)
  sphere {
    0, 1
    scale Radii
    translate Centre
    translate -C * z
    rotate y * Yaw
    rotate -x * Pitch
    translate C * z
  }
#end

// Moist pink tissue: mottled, with a wet sheen.
#macro IC_Caruncle(Centre, Radii, C, Yaw, Pitch, Colour, Seed)
  object {
    IC_CaruncleShape(Centre, Radii, C, Yaw, Pitch)
    texture {
      pigment {
        bozo
        color_map { [0 color Colour * 0.8] [1 color Colour * 1.1] }
        scale 0.25
        translate <Seed * 0.113, Seed * 0.057, Seed * 0.031>
      }
      normal { bumps 0.3 scale 0.12 }
      finish { ambient IC_Ambient diffuse 0.8 specular 0.4 roughness 0.01 }
    }
  }
#end

// The tear meniscus (compiler/scene.py _meniscus): Points[margin][k] along where each lid meets
// the eye; IC_MeniscusTube is margin I's tube of radius R through them, in the lids' frame.
#macro IC_MeniscusTube(Points, I, R)
  #local N = dimension_size(Points, 2);
  sphere_sweep {
    linear_spline N,
    #local K = 0;
    #while (K < N)
      Points[I][K], R
      #local K = K + 1;
    #end
  }
#end

// Tears: a clear shell of water (ior Ior, Fresnel reflection, the wet glint a sharp specular) T thick
// round the meniscus's tube, so the margin and the eye show through it and it shines where it turns
// from the view. Two choices keep it cheap and look right:
// - a shell, not a solid rod: a rod of water 0.4 mm across is a strong lens that images the unlit
//   inside of the lids, a black band along each margin (a real meniscus is a concave wedge of tears
//   between lid and eye, no lens); the shell's two faces nearly cancel;
// - no_reflection: with adc_bailout 0 and the cornea 0.15 mm away, rays reflected between the two
//   at grazing angles split at every bounce down to max_trace_level (a 96 x 72 final render of a
//   half-closed eye, lids at 1 and -1 mm, with a clear rod: 2.97 million rays, 41 thousand without).
//   Reflected rays do not see it: the cornea's mirror image of the margin has no meniscus, and its
//   own inside reflects nothing.
// No shadows: a thread of tears throws none worth tracing.
#macro IC_TearMeniscus(Points, R, T, C, Yaw, Pitch, Ior)
  union {
    // one shell per margin, so that each is bounded on its own
    #local I = 0;
    #while (I < dimension_size(Points, 1))
      difference { IC_MeniscusTube(Points, I, R) IC_MeniscusTube(Points, I, R - T) }
      #local I = I + 1;
    #end
    translate -C * z
    rotate y * Yaw
    rotate -x * Pitch
    translate C * z
    texture {
      pigment { rgbf <1, 1, 1, 1> }
      finish { ambient 0 diffuse 0 specular 0.8 roughness 0.0015 reflection { 0, 1 fresnel on } conserve_energy }
    }
    interior { ior Ior }
    no_shadow
    no_reflection
  }
#end

// Skin: matte, its colour mottled by a seeded pattern (pores and creases at a fraction of a mm).
#macro IC_Lids(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch, Colour, Seed)
  object {
    IC_LidsShape(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
    texture {
      pigment {
        granite
        color_map { [0 color Colour * 0.82] [0.5 color Colour] [1 color Colour * 1.1] }
        scale 0.6
        translate <Seed * 0.137, Seed * 0.071, Seed * 0.029>
      }
      normal { bumps 0.25 scale 0.15 }
      finish { ambient IC_Ambient diffuse 0.85 specular 0.05 roughness 0.05 }
    }
  }
#end
