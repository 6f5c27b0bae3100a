# A brown eye in 12 layers (paper Figure 10): a "smeared" eye - brown eyes show less detail and a
# smudged look, so most layers are the smeared variants.
iriscompile: 1
name: brown-12
description: Smeared brown eye, 12 layers over a dark umber base.
seed: 12
style: smeared
base:
  family: brown
  colour: {mix: [burnt_umber, raw_sienna], ratio: 0.35}
layers:
  - name: first stroma wash
    component: stroma
    colour: {mix: [raw_umber, burnt_umber], ratio: 0.5}
    opacity: 0.7
  - name: warm collarette
    component: collarette
    colour: {mix: [raw_sienna, yellow_ochre], ratio: 0.4}
    opacity: 0.8
  - name: deep stroma
    component: stroma
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.3}
    opacity: 0.6
  - name: sphincter
    component: sphincter
    colour: {mix: [burnt_sienna, burnt_umber], ratio: 0.5}
    opacity: 0.8
  - name: ochre flecks
    component: stroma
    style: dit-dot
    colour: {mix: [yellow_ochre, raw_sienna], ratio: 0.3}
    opacity: 0.5
  - name: limbus
    component: limbus
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.6}
    opacity: 0.85
  - name: umber smear
    component: stroma
    colour: {mix: [raw_umber, burnt_sienna], ratio: 0.3}
    opacity: 0.55
  - name: collarette ring
    components: [collarette, sphincter]
    colour: {mix: [burnt_sienna, raw_sienna], ratio: 0.6}
    opacity: 0.6
  - name: pupil
    component: pupil
    colour: ivory_black
  - name: dark stroma
    component: stroma
    colour: {mix: [burnt_umber, ivory_black], ratio: 0.5}
    opacity: 0.45
  - name: limbus again
    component: limbus
    colour: ivory_black
    opacity: 0.6
  - name: last glaze
    component: stroma
    colour: {mix: [raw_sienna, burnt_umber], ratio: 0.5}
    opacity: 0.35
render: {width: 400, height: 400, quality: final}
