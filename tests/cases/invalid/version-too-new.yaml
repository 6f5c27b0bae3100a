iriscompile: 2
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
