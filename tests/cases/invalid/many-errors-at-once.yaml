name: Bad Name
seed: x
base: {colour: nope}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 2}
  - {component: nothing, colour: nope}
render: {width: 4, quality: ultra}
