base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {pupil_diameter: 2, pupil_offset: [0.9, 0]}
