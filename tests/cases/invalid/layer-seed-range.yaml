base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, seed: -5}
