base: {colour: titanium_white}
layers:
  - {component: {texture: stroma-blue-7}, colour: cobalt_blue}
