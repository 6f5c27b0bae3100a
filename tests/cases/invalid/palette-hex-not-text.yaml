palette: {my_red: 16711680}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
