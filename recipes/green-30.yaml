# A green (hazel) eye in 30 layers (paper Figures 8 and 9): a "dit-dot" eye - well-defined dots and
# fibres - over an olive base. A real green eye is a muted green-grey outer stroma with an amber to
# brown collarette and sphincter zone and a darker limbal ring, not a saturated grass green.
# The ocularist goes back and forth between stroma, collarette, sphincter, limbus and pupil layers,
# fairly opaque fine layers alternating with thin cloudy ones (paper 3.2: that gives depth).
# Wide, cloudy layers use light paints: under equation (2) any paint also dims the light reaching
# the layers below by its colour, so dark paint is kept to fine, sparse dots, fibres and rings.
iriscompile: 1
name: green-30
description: Dit-dot hazel-green eye, 30 layers; grey-green stroma, amber collarette, dark limbus.
seed: 30
style: dit-dot
base:
  family: green
  texture: base-green-2
  colour: {mix: [raw_sienna, viridian], ratio: 0.55}
  under: raw_umber
layers:
  - name: grey-green stroma dots
    component: {texture: stroma-dots-dit-dot-1}
    repeat: 2
    colour: {mix: [titanium_white, viridian], ratio: 0.35}
    opacity: 0.45
    note: many small pale green-grey dots over the ciliary zone
  - name: amber collarette
    component: {texture: collarette-dots-dit-dot-1}
    colour: {mix: [raw_sienna, burnt_umber], ratio: 0.3}
    opacity: 0.7
    note: dots and the beaded wavy ring in amber brown
  - name: sphincter
    component: {texture: sphincter-ring-smeared-1}
    colour: {mix: [raw_sienna, burnt_umber], ratio: 0.55}
    opacity: 0.55
    note: brown ring round the pupil
  - name: limbus
    component: {texture: limbus-ring-detail-2}
    colour: {mix: [viridian, ivory_black], ratio: 0.55}
    opacity: 0.6
    note: narrow dark green-grey rim, fine fibres creeping inwards
  - name: grey fibres
    component: {texture: stroma-radial-detail-3}
    colour: {mix: [titanium_white, raw_umber], ratio: 0.3}
    opacity: 0.3
    note: crisp light warm-grey strokes; they mute the green
  - name: cloudy stroma
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.25}
    opacity: 0.12
    note: a thin pale cloud between the dot layers, for depth
  - name: golden collarette spokes
    component: {texture: collarette-spokes-dit-dot-1}
    repeat: 2
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.5}
    opacity: 0.5
    note: distinct amber spokes from the pupil to the ring
  - name: pupil
    component: {texture: pupil-disc-dit-dot-1}
    colour: ivory_black
    note: black with a dotted margin
  - name: olive fibre dots
    component: {texture: stroma-dots-dit-dot-3}
    colour: {mix: [viridian, payne_grey], ratio: 0.4}
    opacity: 0.35
    note: fine muted green dots strung along radial fibres
  - name: dark sphincter dots
    component: {texture: sphincter-ring-dit-dot-2}
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.3}
    opacity: 0.45
    note: darker brown beads at the pupil
  - name: cool stroma dots
    component: {texture: stroma-dots-dit-dot-2}
    repeat: 2
    colour: {mix: [titanium_white, viridian], ratio: 0.5}
    opacity: 0.35
    note: sage dots of varied size - the scattering part of a hazel eye
  - name: limbus dots
    component: {texture: limbus-ring-dit-dot-1}
    colour: {mix: [viridian, ivory_black], ratio: 0.45}
    opacity: 0.5
    note: the rim, with dots scattered inwards
  - name: sphincter, second coat
    component: {texture: sphincter-ring-smeared-2}
    colour: {mix: [burnt_umber, raw_sienna], ratio: 0.5}
    opacity: 0.4
    note: narrow patchy brown ring over the first
  - name: pale cloud
    component: {texture: stroma-smear-smeared-1}
    style: smeared
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.2}
    opacity: 0.12
    note: transparent, cloudy; softens the dots below
  - name: brown freckles and collarette dots
    components: [{texture: collarette-dots-dit-dot-2}, {texture: stroma-dots-dit-dot-4}]
    colour: {mix: [burnt_sienna, raw_sienna], ratio: 0.55}
    opacity: 0.45
    note: fine collarette dots and a few naevus-like spots
  - name: light fibres
    component: {texture: stroma-radial-detail-1}
    repeat: 2
    style: detail
    colour: {mix: [titanium_white, viridian], ratio: 0.25}
    opacity: 0.25
    note: fine pale fibres
  - name: pupil again
    component: {texture: pupil-disc-smeared-2}
    colour: ivory_black
    note: the pupil takes several coats
  - name: collarette and sphincter, amber
    components: [{texture: collarette-spokes-smeared-1}, {texture: sphincter-ring-dit-dot-1}]
    colour: {mix: [raw_sienna, yellow_ochre], ratio: 0.3}
    opacity: 0.4
    note: warms the whole pupillary zone
  - name: cloudy umber
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    colour: {mix: [titanium_white, raw_umber], ratio: 0.35}
    opacity: 0.12
    note: a thin warm-grey cloud
  - name: green-yellow flecks
    component: {texture: stroma-dots-dit-dot-1}
    repeat: 2
    colour: {mix: [yellow_ochre, raw_umber], ratio: 0.35}
    opacity: 0.35
    note: lipochrome flecks over the ciliary zone
  - name: limbus, soft outer
    component: {texture: limbus-ring-smeared-1}
    colour: {mix: [raw_umber, viridian], ratio: 0.5}
    opacity: 0.35
    note: soft olive darkening towards the root
  - name: collarette spokes, fine
    component: {texture: collarette-spokes-detail-1}
    style: detail
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.6}
    opacity: 0.4
    note: fine amber spokes to a wavy ring
  - name: dark fibres
    component: {texture: stroma-radial-detail-2}
    style: detail
    colour: {mix: [raw_umber, ivory_black], ratio: 0.3}
    opacity: 0.2
    note: very fine, broken darker fibres - crypts between the light ones
  - name: fine ochre dots
    component: {texture: stroma-dots-dit-dot-3}
    colour: {mix: [yellow_ochre, titanium_white], ratio: 0.4}
    opacity: 0.3
    note: light fine dots along the fibres
  - name: final glaze
    component: {texture: stroma-smear-smeared-2}
    style: smeared
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.15}
    opacity: 0.1
    note: a last thin warm cloud ties the layers together
render: {width: 400, height: 400, quality: final}
