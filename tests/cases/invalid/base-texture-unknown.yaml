base: {colour: titanium_white, texture: base-blue-99}
layers:
  - {component: stroma, colour: cobalt_blue}
