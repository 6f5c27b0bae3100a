base: {colour: titanium_white}
layers:
  - {component: {component: iris}, colour: cobalt_blue}
