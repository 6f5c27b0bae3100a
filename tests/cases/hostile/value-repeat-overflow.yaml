base: {colour: titanium_white}
layers:
  - {name: l0, component: stroma, colour: cobalt_blue, repeat: 50}
  - {name: l1, component: stroma, colour: cobalt_blue, repeat: 50}
  - {name: l2, component: stroma, colour: cobalt_blue, repeat: 50}
  - {name: l3, component: stroma, colour: cobalt_blue, repeat: 50}
  - {name: l4, component: stroma, colour: cobalt_blue, repeat: 50}
