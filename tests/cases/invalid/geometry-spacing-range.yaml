base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {layer_spacing: 0}
