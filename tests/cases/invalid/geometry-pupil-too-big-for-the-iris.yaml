base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {iris_diameter: 9, pupil_diameter: 7.5}
