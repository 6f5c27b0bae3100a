base: {colour: {mix: []}}
layers:
  - {component: stroma, colour: cobalt_blue}
