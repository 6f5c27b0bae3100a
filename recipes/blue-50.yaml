# A blue eye in 50 layers (paper Figure 10): a "detail" eye - light eyes show the most detail - over
# a base with a fair amount of white (paper 2.2 and Figure 5). A real blue iris is a greyish light
# blue, not a saturated one: fine light radial fibres over a white-blue ground, a paler grey
# collarette ring and a darker blue-grey limbal ring.
# The ocularist goes back and forth between stroma, collarette, sphincter, limbus and pupil layers,
# fine fairly opaque fibre layers alternating with thin cloudy ones (paper 3.2: depth).
# Most paints here are light: under equation (2) any paint also dims the light reaching the layers
# below by its colour, so dark blues are kept to sparse fibres, crypts and the rims.
iriscompile: 1
name: blue-50
description: Detail blue eye, 50 layers over a white-blue base; grey collarette, blue-grey limbus.
seed: 50
style: detail
base:
  family: blue
  texture: base-blue-1
  colour: {mix: [titanium_white, cerulean_blue], ratio: 0.4}
  under: {mix: [payne_grey, titanium_white], ratio: 0.3}
layers:
  - name: light stroma fibres
    component: {texture: stroma-radial-detail-1}
    repeat: 2
    colour: {mix: [titanium_white, payne_grey], ratio: 0.2}
    opacity: 0.45
    note: fine pale fibres over the whole stroma
  - name: fine white fibres
    component: {texture: stroma-radial-detail-2}
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.1}
    opacity: 0.4
    note: very fine broken fibres, nearly white
  - name: blue-grey cloud
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    repeat: 2
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.3}
    opacity: 0.15
    note: thin cloudy glaze between the fibre layers, for depth
  - name: limbus
    component: {texture: limbus-ring-detail-1}
    colour: {mix: [payne_grey, prussian_blue], ratio: 0.4}
    opacity: 0.55
    note: dark blue-grey rim fraying into fibres
  - name: grey collarette
    component: {texture: collarette-spokes-detail-1}
    repeat: 2
    colour: {mix: [titanium_white, payne_grey], ratio: 0.3}
    opacity: 0.5
    note: pale grey spokes and the wavy collarette ring
  - name: sphincter
    component: {texture: sphincter-ring-detail-1}
    colour: {mix: [payne_grey, titanium_white], ratio: 0.4}
    opacity: 0.4
    note: grey ring with fine striations near the pupil
  - name: white-blue fibres
    component: {texture: stroma-radial-detail-3}
    repeat: 4
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.1}
    opacity: 0.3
    note: crisp strokes fanning out to the root
  - name: grey cloud
    component: {texture: stroma-smear-smeared-1}
    style: smeared
    repeat: 2
    colour: {mix: [titanium_white, payne_grey], ratio: 0.25}
    opacity: 0.12
    note: transparent, cloudy
  - name: pupil
    component: {texture: pupil-disc-detail-1}
    colour: ivory_black
    note: black with a finely ruffed margin
  - name: crypts
    component: {texture: stroma-crypts-detail-1}
    repeat: 3
    colour: {mix: [titanium_white, payne_grey], ratio: 0.55}
    opacity: 0.3
    note: fibres with crypts between them, a shade darker than the ground
  - name: limbus, narrow
    component: {texture: limbus-ring-detail-2}
    colour: {mix: [prussian_blue, payne_grey], ratio: 0.6}
    opacity: 0.5
    note: narrow dark rim with long fibres creeping inwards
  - name: pale collarette ring
    component: {texture: collarette-dots-detail-1}
    repeat: 2
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.12}
    opacity: 0.5
    note: pin-point pale dots and a fine ring, faintly warm
  - name: very fine fibres
    component: {texture: stroma-radial-detail-2}
    repeat: 4
    colour: {mix: [titanium_white, payne_grey], ratio: 0.15}
    opacity: 0.3
    note: broken fibres, light grey
  - name: sphincter, striations
    component: {texture: sphincter-ring-detail-2}
    colour: {mix: [payne_grey, raw_umber], ratio: 0.15}
    opacity: 0.35
    note: narrow crisp ring of fine striations
  - name: soft blue depth
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    repeat: 3
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.3}
    opacity: 0.12
    note: three thin pale blue glazes
  - name: fibre dots
    component: {texture: stroma-dots-dit-dot-3}
    style: dit-dot
    repeat: 3
    colour: {mix: [payne_grey, cerulean_blue], ratio: 0.3}
    opacity: 0.25
    note: fine darker dots strung along the fibres
  - name: pupil again
    component: {texture: pupil-disc-smeared-2}
    colour: ivory_black
    note: a second coat
  - name: limbus, blue-grey
    component: {texture: limbus-ring-dit-dot-1}
    repeat: 2
    colour: {mix: [payne_grey, cerulean_blue], ratio: 0.3}
    opacity: 0.4
    note: rim with dots scattered inwards
  - name: grey collarette spokes
    component: {texture: collarette-spokes-detail-2}
    repeat: 2
    colour: {mix: [titanium_white, payne_grey], ratio: 0.25}
    opacity: 0.45
    note: very fine spokes to a thin zig-zag ring
  - name: light fibres, top
    component: {texture: stroma-radial-detail-1}
    repeat: 4
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.15}
    opacity: 0.3
    note: the last layers of fine white fibres
  - name: sphincter and pupil margin
    components: [{texture: sphincter-ring-detail-1}, {texture: pupil-disc-detail-1}]
    colour: {mix: [payne_grey, ivory_black], ratio: 0.3}
    opacity: 0.35
    note: darkens the pupillary margin
  - name: crypts, top
    component: {texture: stroma-crypts-detail-1}
    repeat: 2
    colour: {mix: [payne_grey, titanium_white], ratio: 0.5}
    opacity: 0.25
    note: a few more crypts
  - name: limbus, outer
    component: {texture: limbus-ring-detail-2}
    repeat: 2
    colour: {mix: [prussian_blue, payne_grey], ratio: 0.5}
    opacity: 0.35
    note: the darkest rim at the root
  - name: white highlights
    component: {texture: stroma-radial-detail-2}
    repeat: 2
    colour: titanium_white
    opacity: 0.25
    note: a few bright fibres on top
  - name: final glaze
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    colour: {mix: [titanium_white, payne_grey], ratio: 0.2}
    opacity: 0.1
    note: one last thin grey cloud
render: {width: 512, height: 512, quality: final}
