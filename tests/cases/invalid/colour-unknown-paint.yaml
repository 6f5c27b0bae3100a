base: {colour: cobalt_blu}
layers:
  - {component: stroma, colour: cobalt_blue}
