# A green eye in 30 layers (paper Figures 8 and 9): a "dit-dot" eye over a green base, the ocularist
# going back and forth between stroma, collarette, sphincter, limbus and pupil layers.
iriscompile: 1
name: green-30
description: Dit-dot green eye, 30 layers; hazel collarette, viridian stroma.
seed: 30
style: dit-dot
base:
  family: green
  colour: {mix: [viridian, yellow_ochre], ratio: 0.35}
layers:
  - name: stroma, first pass
    component: stroma
    repeat: 3
    colour: {mix: [viridian, payne_grey], ratio: 0.3}
    opacity: 0.6
  - name: hazel collarette
    component: collarette
    repeat: 2
    colour: {mix: [raw_sienna, yellow_ochre], ratio: 0.5}
    opacity: 0.75
  - name: sphincter
    component: sphincter
    colour: {mix: [burnt_sienna, raw_umber], ratio: 0.4}
    opacity: 0.7
  - name: light stroma dots
    component: stroma
    style: detail
    repeat: 3
    colour: {mix: [titanium_white, viridian], ratio: 0.6}
    opacity: 0.45
  - name: limbus
    component: limbus
    colour: {mix: [prussian_blue, viridian], ratio: 0.4}
    opacity: 0.7
  - name: cloudy stroma
    component: stroma
    style: smeared
    repeat: 3
    colour: {mix: [viridian, cerulean_blue], ratio: 0.3}
    opacity: 0.35
  - name: ochre flecks and collarette
    components: [collarette, stroma]
    repeat: 2
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.25}
    opacity: 0.5
  - name: pupil
    component: pupil
    repeat: 2
    colour: ivory_black
  - name: deep green stroma
    component: stroma
    repeat: 4
    colour: {mix: [viridian, prussian_blue], ratio: 0.35}
    opacity: 0.4
  - name: sphincter again
    component: sphincter
    colour: {mix: [raw_umber, burnt_sienna], ratio: 0.5}
    opacity: 0.5
  - name: limbus, darker
    component: limbus
    repeat: 2
    colour: {mix: [payne_grey, ivory_black], ratio: 0.5}
    opacity: 0.55
  - name: fine light dots
    component: stroma
    style: detail
    repeat: 3
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.3}
    opacity: 0.35
  - name: collarette spokes
    component: collarette
    style: detail
    repeat: 2
    colour: {mix: [raw_sienna, viridian], ratio: 0.4}
    opacity: 0.45
  - name: final glaze
    component: stroma
    style: smeared
    colour: {mix: [viridian, yellow_ochre], ratio: 0.5}
    opacity: 0.25
render: {width: 400, height: 400, quality: final}
