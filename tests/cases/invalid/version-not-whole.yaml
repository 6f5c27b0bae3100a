iriscompile: 1.5
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
