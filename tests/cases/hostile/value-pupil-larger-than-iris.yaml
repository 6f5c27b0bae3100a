base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 0.5}
geometry: {iris_diameter: 10, pupil_diameter: 9}
