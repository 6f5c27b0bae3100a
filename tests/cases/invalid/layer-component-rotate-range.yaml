base: {colour: titanium_white}
layers:
  - {component: {component: stroma, rotate: 720}, colour: cobalt_blue}
