base: {family: blue}
layers:
  - {component: stroma, colour: cobalt_blue}
