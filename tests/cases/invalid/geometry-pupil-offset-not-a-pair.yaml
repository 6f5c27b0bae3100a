base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {pupil_offset: [0.3]}
