layers:
  - {component: stroma, colour: cobalt_blue}
