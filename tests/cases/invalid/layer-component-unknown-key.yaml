base: {colour: titanium_white}
layers:
  - {component: {component: stroma, angle: 10}, colour: cobalt_blue}
