base: {colour: titanium_white, texture: Base Blue}
layers:
  - {component: stroma, colour: cobalt_blue}
