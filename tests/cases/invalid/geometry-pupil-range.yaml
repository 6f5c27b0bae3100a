base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {pupil_diameter: 0.5}
