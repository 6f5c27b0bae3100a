base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {iris_diameter: 11, pupil_diameter: 9.5}
