base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {segment_length: 5}
