base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacty: 0.5}
