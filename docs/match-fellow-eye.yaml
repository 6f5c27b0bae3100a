# match-fellow-eye: matched by `iriscompile match match-photo.jpg` from the photograph.
# Pupil 128.1,128.5,45.1 and iris 127.7,128.5,91.1 (x,y,radius in px); 56% of the iris was usable.
# White balance: a grey/white reference in the photo.
# Measured in linear light on the unwrapped iris, pupil to limbus (as sRGB hex):
#   pupillary zone  #8e705b
#   collarette      #c09149
#   ciliary zone    #be8f43
#   limbal ring     #a17a3c
#   dominant 1      #c6953e  49% of the iris, broad
#   dominant 2      #a37537  20% of the iris, fine
#   dominant 3      #ab9078  17% of the iris, broad
#   dominant 4      #6d4830  14% of the iris, fine
# Style dit-dot (texture contrast 7.6 L*), base family brown.
# Each layer's colour was solved so that the render matches those zones, then mixed from the
# palette; the render of this recipe differs from the photo by dE00 inner third 0.6, middle third 0.8, outer third 3.4.
# Check it: iriscompile render THIS.yaml -o eye.png; adjust a layer's opacity or paints freely.
#
iriscompile: 1
name: match-fellow-eye
description: Matched from a photograph; brown eye, dit-dot style.
seed: 13490
style: dit-dot
base:
  family: brown
  texture: base-brown-1
  colour: {mix: [burnt_sienna, yellow_ochre], ratio: 0.79}   # 21 parts burnt_sienna + 79 parts yellow_ochre, #c28632
layers:
  - name: stroma
    component: {texture: stroma-dots-dit-dot-1}
    colour: {mix: [yellow_ochre, cerulean_blue], ratio: 0.17}   # 83 parts yellow_ochre + 17 parts cerulean_blue, #b3cb34
    opacity: 0.53
    note: "matches the dominant colour, 49% of the iris"
  - name: accent 1
    component: {texture: stroma-dots-dit-dot-2}
    colour: {mix: [yellow_ochre, cerulean_blue], ratio: 0.22}   # 78 parts yellow_ochre + 22 parts cerulean_blue, #9dca33
    opacity: 0.06
    note: "matches dominant colour 2: 20% of the iris, fine, mostly at the ciliary zone"
  - name: accent 2
    component: {texture: stroma-dots-dit-dot-3}
    colour: {mix: [titanium_white, cobalt_blue], ratio: 0.20}   # 80 parts titanium_white + 20 parts cobalt_blue, #c5d1e4
    opacity: 0.40
    note: "matches dominant colour 3: 17% of the iris, broad, mostly at the pupillary zone"
  - name: collarette
    component: {texture: collarette-dots-dit-dot-1}
    colour: {mix: [raw_umber, payne_grey], ratio: 0.18}   # 82 parts raw_umber + 18 parts payne_grey, #714244
    opacity: 0.89
    note: "matches the collarette's colour"
  - name: sphincter
    component: {texture: sphincter-ring-dit-dot-1}
    colour: {mix: [titanium_white, raw_sienna], ratio: 0.01}   # 99 parts titanium_white + 1 parts raw_sienna, #f3efe9
    opacity: 0.41
    note: "matches the pupillary zone's colour"
  - name: limbal shadow
    component: {texture: limbus-ring-smeared-2}
    colour: {mix: [yellow_ochre, cerulean_blue], ratio: 0.02}   # 98 parts yellow_ochre + 2 parts cerulean_blue, #cca83a
    opacity: 1.00
    note: "matches the darkening towards the limbus (a broad, soft ring)"
  - name: limbal ring
    component: {texture: limbus-ring-dit-dot-1}
    colour: {mix: [ivory_black, raw_sienna], ratio: 0.79}   # 21 parts ivory_black + 79 parts raw_sienna, #9c733a
    opacity: 0.46
    note: "matches the limbal ring's colour"
geometry:
  pupil_diameter: 4.85
render: {width: 400, height: 400, quality: final}
