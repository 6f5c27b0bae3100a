base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 0.5}
geometry: {layer_spacing: 1e999}
