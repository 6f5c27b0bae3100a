# A brown eye in 12 layers (paper Figure 10): a "smeared" eye - brown eyes show less detail and a
# smudged look (paper 2.2). The dense umber base carries the colour; over it the ocularist goes back
# and forth between stroma, collarette, sphincter, limbus and pupil, alternating fine, fairly opaque
# layers (thin dark fibres, crypts) with thin cloudy glazes that smudge them (paper 3.2: depth).
# Dark paint is kept to fine, sparse textures: under equation (2) every painted texel also dims
# the light reaching the layers below by the paint's colour, so a wide dark smear turns to a blotch.
iriscompile: 1
name: brown-12
description: Smeared brown eye, 12 layers over a dense umber base; warm golden collarette.
seed: 12
style: smeared
base:
  family: brown
  texture: base-brown-1
  colour: {mix: [burnt_umber, raw_sienna], ratio: 0.45}
  under: burnt_umber
layers:
  - name: fine stroma fibres
    component: {texture: stroma-radial-detail-2}
    colour: {mix: [burnt_umber, raw_umber], ratio: 0.4}
    opacity: 0.4
    note: very fine broken radial fibres, darker than the base - the fine texture
  - name: golden collarette zone
    component: {texture: collarette-spokes-smeared-1}
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.4}
    opacity: 0.6
    note: warm lipochrome glow in the pupillary zone, soft spokes to a soft ring
  - name: crypts
    component: {texture: stroma-dots-dit-dot-2}
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.5}
    opacity: 0.4
    note: a few darker pits of varied size
  - name: sphincter
    component: {texture: sphincter-ring-smeared-1}
    colour: {mix: [burnt_umber, burnt_sienna], ratio: 0.4}
    opacity: 0.5
    note: soft red-brown ring close to the pupil
  - name: golden fibres
    component: {texture: stroma-radial-detail-3}
    colour: {mix: [raw_sienna, yellow_ochre], ratio: 0.3}
    opacity: 0.2
    note: lighter strokes fanning out to the root
  - name: limbus
    component: {texture: limbus-ring-smeared-1}
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.5}
    opacity: 0.7
    note: fuzzy dark rim
  - name: cloudy warm glaze
    component: {texture: stroma-smear-smeared-2}
    colour: {mix: [raw_sienna, yellow_ochre], ratio: 0.5}
    opacity: 0.2
    note: thin, transparent cloud that smudges the fibres and gives depth
  - name: collarette and sphincter, gold
    components: [{texture: collarette-dots-dit-dot-1}, {texture: sphincter-ring-dit-dot-1}]
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.5}
    opacity: 0.5
    note: golden dots on the wavy collarette ring and round the pupil
  - name: pupil
    component: {texture: pupil-disc-smeared-1}
    colour: ivory_black
    note: soft-edged black
  - name: dark fibres
    component: {texture: stroma-radial-detail-1}
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.3}
    opacity: 0.35
    note: a second, darker set of fibres between the golden ones
  - name: limbus, frayed
    component: {texture: limbus-ring-detail-1}
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.5}
    opacity: 0.4
    note: the rim's inner edge frays into the stroma
  - name: last warm smudge
    component: {texture: stroma-smear-smeared-3}
    colour: {mix: [raw_sienna, burnt_umber], ratio: 0.35}
    opacity: 0.25
    note: a thin warm smear brushed over everything softens the detail
render: {width: 400, height: 400, quality: final}
