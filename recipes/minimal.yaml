# The smallest useful recipe: an opaque base and two painted layers.
# A light, greyish blue: the base holds a fair amount of white (paper Figure 5).
iriscompile: 1
name: minimal
description: A white-blue base, one layer of pale stroma dots and a dark blue-grey limbus.
seed: 1
style: dit-dot
base:
  family: blue
  colour: {mix: [titanium_white, cobalt_blue], ratio: 0.45}
  under: {mix: [payne_grey, titanium_white], ratio: 0.3}
layers:
  - name: stroma
    component: stroma
    colour: {mix: [titanium_white, payne_grey], ratio: 0.2}
    opacity: 0.5
    note: pale grey dots over the whole stroma
  - name: limbus
    component: {texture: limbus-ring-detail-2}
    colour: {mix: [payne_grey, cobalt_blue], ratio: 0.3}
    opacity: 0.55
    note: narrow darker blue-grey rim, fibres creeping inwards
render: {width: 256, height: 256, quality: final}
