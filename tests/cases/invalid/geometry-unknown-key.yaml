base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {iris_diametre: 12}
