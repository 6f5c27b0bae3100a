palette: [a, b]
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
