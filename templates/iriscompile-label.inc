// iriscompile-label.inc - the label render for ground truth (`Options(label=True)`).
//
// Flat emissive colours, no lights, no reflection, antialiasing off: each pixel says which part of
// the eye it shows *through the cornea*. The cornea keeps its geometry and index of refraction
// (the same surfaces as the normal scene), so the boundaries land where the camera sees them.
//   iris (the base layer, the painted layers left out)  IC_LabelIrisColour   (green)
//   sclera                                               IC_LabelScleraColour (blue)
//   eyelids and the skin round them                      IC_LabelLidColour    (red)
//   eyelashes                                            IC_LabelLashColour   (magenta)
//   pupil (the eye's black interior seen through the hole in the iris), anything else: black
// Needs iriscompile.inc (IC_Unit, IC_Revolution).
// The same file has the highlight pass's black eye (IC_LabelBlack), under the real IC_Cornea.

#ifndef (IC_Label)
  #declare IC_Label = true;
#end
#declare IC_LabelIrisColour = rgb <0, 1, 0>;
#declare IC_LabelScleraColour = rgb <0, 0, 1>;
#declare IC_LabelFinish = finish { ambient 0 diffuse 0 specular 0 phong 0 emission 1 }

#macro IC_LabelFlat(Shape, Colour)
  object {
    Shape
    texture { pigment { color Colour } finish { IC_LabelFinish } }
    interior_texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 emission 0 } }
    no_shadow
  }
#end

// Surface: the sclera's shape (IC_Sclera_Surface: a smooth sphere zone, or a custom profile's cones)
#macro IC_LabelSclera(Surface)
  IC_LabelFlat(Surface, IC_LabelScleraColour)
#end

#macro IC_LabelBase(Cones)
  IC_LabelFlat(IC_Revolution(Cones), IC_LabelIrisColour)
#end

// The base cut to the shape of a pupil that is not round and centred: Hole is 1 on the iris and
// 0 in the pupil (iriscompile/eye/pupilmaps.py), on the iris disc like every map.
#macro IC_LabelBaseCut(Cones, Hole)
  object {
    IC_Revolution(Cones)
    texture {
      pigment { IC_MaskPattern(Hole, 0) color_map { [0.5 rgbt <0, 0, 0, 1>] [0.5 IC_LabelIrisColour] } }
      finish { IC_LabelFinish }
    }
    interior_texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 emission 0 } }
    no_shadow
  }
#end

// The anterior chamber of IC_Cornea without its tear-film reflection: one closed solid, one interior
// (Front is the corneal front's shape, as in IC_Cornea).
#macro IC_LabelCornea(Front, Back, Rim, Ior)
  union {
    object { Front }
    object { IC_Revolution(Back) }
    object { IC_Revolution(Rim) }
    texture { pigment { rgbf <1, 1, 1, 1> } finish { ambient 0 diffuse 0 specular 0 reflection 0 } }
    interior { ior Ior }
    no_shadow
  }
#end

#macro IC_LabelAqueous(Front, Back, Rim, Ior)
  union {
    object { IC_Revolution(Front) }
    object { IC_Revolution(Back) }
    object { IC_Revolution(Rim) }
    texture { pigment { rgbf <1, 1, 1, 1> } finish { ambient 0 diffuse 0 specular 0 reflection 0 } }
    interior { ior Ior }
    no_shadow
  }
#end

// Behind the pupil: black, as in the eye (IC_PupilBackstop).
#macro IC_LabelBackstop(Cones)
  IC_LabelFlat(IC_Revolution(Cones), rgb 0)
#end

// The highlight pass (groundtruth.emit_highlight): every surface of the eye black and matte under
// the real IC_Cornea and the scene's lights, so what shows is the cornea's reflection of them.
// Shape: an object (IC_Sclera_Surface, or IC_Revolution of a cone array).
#macro IC_LabelBlack(Shape)
  object {
    Shape
    texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 specular 0 phong 0 reflection 0 emission 0 } }
    no_shadow
  }
#end

// The eyelids and the skin round them (IC_LidsShape): the eyelid class, red.
#declare IC_LabelLidColour = rgb <1, 0, 0>;
#macro IC_LabelLids(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
  object {
    IC_LidsShape(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
    texture { pigment { color IC_LabelLidColour } finish { IC_LabelFinish } }
    no_shadow
  }
#end

// The same, black and matte, for the highlight pass: lids hide the cornea's reflections behind them.
#macro IC_LabelBlackLids(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
  object {
    IC_LidsShape(C, Inner, Outer, FaceZ, UpY, UpR, LoY, LoR, Yaw, Pitch)
    texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 specular 0 phong 0 reflection 0 emission 0 } }
    no_shadow
  }
#end

// The lashes (IC_LashesShape): the eyelash class, magenta.
#declare IC_LabelLashColour = rgb <1, 0, 1>;
#macro IC_LabelLashes(Points, R0, R1, C, Yaw, Pitch)
  object {
    IC_LashesShape(Points, R0, R1, C, Yaw, Pitch)
    texture { pigment { color IC_LabelLashColour } finish { IC_LabelFinish } }
    no_shadow
  }
#end

// The same, black and matte, for the highlight pass.
#macro IC_LabelBlackLashes(Points, R0, R1, C, Yaw, Pitch)
  object {
    IC_LashesShape(Points, R0, R1, C, Yaw, Pitch)
    texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 specular 0 phong 0 reflection 0 emission 0 } }
    no_shadow
  }
#end

// The caruncle is periocular tissue: the eyelid class. The tear meniscus is left out of the label
// render (a wet film on the margin's edge: the pixel is the lid's or the eye's behind it) and drawn
// in the highlight pass, where its reflections of the lights are highlights.
#macro IC_LabelCaruncle(Centre, Radii, C, Yaw, Pitch)
  object {
    IC_CaruncleShape(Centre, Radii, C, Yaw, Pitch)
    texture { pigment { color IC_LabelLidColour } finish { IC_LabelFinish } }
    no_shadow
  }
#end

#macro IC_LabelBlackCaruncle(Centre, Radii, C, Yaw, Pitch)
  object {
    IC_CaruncleShape(Centre, Radii, C, Yaw, Pitch)
    texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 specular 0 phong 0 reflection 0 emission 0 } }
    no_shadow
  }
#end
