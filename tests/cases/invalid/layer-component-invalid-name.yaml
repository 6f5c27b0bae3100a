base: {colour: titanium_white}
layers:
  - {component: Stroma Fibres, colour: cobalt_blue}
