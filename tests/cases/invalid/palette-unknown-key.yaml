palette: {my_red: {srgb: '#ff0000', rgb: 1}}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
