# The smallest useful recipe: an opaque base and two painted layers.
iriscompile: 1
name: minimal
description: A blue-grey base, one stroma layer and a dark limbus.
seed: 1
style: dit-dot
base:
  family: blue
  colour: {mix: [titanium_white, cobalt_blue], ratio: 0.45}
layers:
  - name: stroma
    component: stroma
    colour: {mix: [cobalt_blue, payne_grey], ratio: 0.4}
    opacity: 0.7
  - name: limbus
    component: limbus
    colour: prussian_blue
    opacity: 0.8
render: {width: 256, height: 256, quality: final}
