base: {colour: titanium_white}
layers:
  - {component: 5, colour: cobalt_blue}
