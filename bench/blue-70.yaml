# The bundled blue-50 recipe with 20 more layers: the 70-layer case of bench/run.py.
# A recipe like any other; it started as a copy of recipes/blue-50.yaml.
# A blue eye in 50 layers (paper Figure 10): a "detail" eye - light eyes show the most detail - over
# a base with a fair amount of white (paper 2.2 and Figure 5).
iriscompile: 1
name: blue-70
description: Detail blue eye, 50 layers over a white-blue base.
seed: 50
style: detail
base:
  family: blue
  colour: {mix: [titanium_white, cerulean_blue], ratio: 0.5}
layers:
  - name: blue stroma fibres
    component: stroma
    repeat: 6
    colour: {mix: [cobalt_blue, cerulean_blue], ratio: 0.5}
    opacity: 0.5
  - name: white stroma
    component: stroma
    repeat: 4
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.25}
    opacity: 0.45
  - name: collarette
    component: collarette
    repeat: 3
    colour: {mix: [titanium_white, yellow_ochre], ratio: 0.3}
    opacity: 0.55
  - name: sphincter
    component: sphincter
    repeat: 2
    colour: {mix: [payne_grey, raw_umber], ratio: 0.4}
    opacity: 0.5
  - name: limbus
    component: limbus
    repeat: 2
    colour: {mix: [prussian_blue, payne_grey], ratio: 0.4}
    opacity: 0.6
  - name: deep blue dots
    component: stroma
    style: dit-dot
    repeat: 5
    colour: {mix: [prussian_blue, cobalt_blue], ratio: 0.5}
    opacity: 0.4
  - name: grey cloud
    component: stroma
    style: smeared
    repeat: 4
    colour: {mix: [payne_grey, titanium_white], ratio: 0.5}
    opacity: 0.25
  - name: pupil
    component: pupil
    repeat: 2
    colour: ivory_black
  - name: light fibres
    component: stroma
    repeat: 6
    colour: {mix: [titanium_white, cobalt_blue], ratio: 0.35}
    opacity: 0.4
  - name: collarette spokes and dots
    components: [collarette, stroma]
    repeat: 3
    colour: {mix: [titanium_white, raw_sienna], ratio: 0.2}
    opacity: 0.4
  - name: sphincter ring
    component: sphincter
    colour: {mix: [prussian_blue, payne_grey], ratio: 0.5}
    opacity: 0.45
  - name: limbus, outer
    component: limbus
    repeat: 3
    colour: {mix: [prussian_blue, ivory_black], ratio: 0.3}
    opacity: 0.5
  - name: cerulean detail
    component: stroma
    repeat: 6
    colour: {mix: [cerulean_blue, titanium_white], ratio: 0.4}
    opacity: 0.35
  - name: final white glaze
    component: stroma
    style: smeared
    repeat: 3
    colour: {mix: [titanium_white, payne_grey], ratio: 0.2}
    opacity: 0.2
  - name: extra stroma (bench)
    component: stroma
    repeat: 10
    colour: {mix: [cobalt_blue, titanium_white], ratio: 0.4}
    opacity: 0.3
  - name: extra collarette and limbus (bench)
    components: [collarette, limbus]
    repeat: 4
    colour: {mix: [payne_grey, cobalt_blue], ratio: 0.5}
    opacity: 0.3
  - name: extra glaze (bench)
    component: stroma
    style: smeared
    repeat: 6
    colour: {mix: [titanium_white, cerulean_blue], ratio: 0.3}
    opacity: 0.15
render: {width: 512, height: 512, quality: final}
