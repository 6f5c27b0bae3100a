base: {colour: titanium_white}
layers:
  - {component: stroma-fibres, colour: cobalt_blue}
