base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
sensor: {read_noise: 5}
