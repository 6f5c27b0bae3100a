base: {colour: titanium_white}
layers:
  - {component: {texture: 12}, colour: cobalt_blue}
