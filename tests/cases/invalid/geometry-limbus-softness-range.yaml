base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {limbus_softness: -1}
