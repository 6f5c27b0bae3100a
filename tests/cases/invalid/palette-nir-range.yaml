palette: {my_red: {srgb: '#ff0000', nir: 1.5}}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
