base: {colour: titanium_white, color: blue}
layers:
  - {component: stroma, colour: cobalt_blue}
