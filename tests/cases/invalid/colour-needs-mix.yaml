base: {colour: {ratio: 0.5}}
layers:
  - {component: stroma, colour: cobalt_blue}
