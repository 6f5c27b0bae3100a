description: {a: 1}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
