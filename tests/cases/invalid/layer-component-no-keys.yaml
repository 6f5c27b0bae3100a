base: {colour: titanium_white}
layers:
  - {component: {rotate: 10}, colour: cobalt_blue}
