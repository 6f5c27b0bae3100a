seed: 2147483648
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
