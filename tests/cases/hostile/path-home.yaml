base: {colour: titanium_white}
layers:
  - {component: {file: ~/x.png}, colour: cobalt_blue}
