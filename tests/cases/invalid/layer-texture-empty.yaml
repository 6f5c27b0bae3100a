base: {colour: titanium_white}
layers:
  - {component: {texture: ""}, colour: cobalt_blue}
