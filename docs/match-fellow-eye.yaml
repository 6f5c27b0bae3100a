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
# palette; the render of this recipe differs from the photo by dE00 inner third 0.9, middle third 0.9, outer third 0.6.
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
  colour: {mix: [raw_umber, yellow_ochre], ratio: 0.77}   # 23 parts raw_umber + 77 parts yellow_ochre, #b98d3a
layers:
  - name: stroma
    component: {texture: stroma-dots-dit-dot-1}
    colour: {mix: [raw_sienna, cobalt_blue], ratio: 0.05}   # 95 parts raw_sienna + 5 parts cobalt_blue, #c67538
    opacity: 0.09
    note: "matches the dominant colour, 49% of the iris"
  - name: accent 1
    component: {texture: stroma-dots-dit-dot-2}
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.64}   # 36 parts titanium_white + 64 parts yellow_ochre, #d4bb81
    opacity: 0.05
    note: "matches dominant colour 2: 20% of the iris, fine, mostly at the ciliary zone"
  - name: accent 2
    component: {texture: stroma-dots-dit-dot-3}
    colour: {mix: [titanium_white, raw_umber], ratio: 0.40}   # 60 parts titanium_white + 40 parts raw_umber, #cab39c
    opacity: 0.45
    note: "matches dominant colour 3: 17% of the iris, broad, mostly at the pupillary zone"
  - name: collarette
    component: {texture: collarette-dots-dit-dot-1}
    colour: {mix: [raw_umber, prussian_blue], ratio: 0.11}   # 89 parts raw_umber + 11 parts prussian_blue, #71443a
    opacity: 1.00
    note: "matches the collarette's colour"
  - name: sphincter
    component: {texture: sphincter-ring-dit-dot-1}
    colour: {mix: [titanium_white, ivory_black], ratio: 0.26}   # 74 parts titanium_white + 26 parts ivory_black, #cab8a7
    opacity: 0.97
    note: "matches the pupillary zone's colour"
  - name: limbal shadow
    component: {texture: limbus-ring-smeared-2}
    colour: {mix: [yellow_ochre, prussian_blue], ratio: 0.06}   # 94 parts yellow_ochre + 6 parts prussian_blue, #cab735
    opacity: 0.10
    note: "matches the darkening towards the limbus (a broad, soft ring)"
  - name: limbal ring
    component: {texture: limbus-ring-dit-dot-1}
    colour: {mix: [titanium_white, raw_sienna], ratio: 0.57}   # 43 parts titanium_white + 57 parts raw_sienna, #d4b58c
    opacity: 0.97
    note: "matches the limbal ring's colour"
geometry:
  pupil_diameter: 4.85
render: {width: 400, height: 400, quality: final}
