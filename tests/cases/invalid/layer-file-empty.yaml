base: {colour: titanium_white}
layers:
  - {component: {file: ""}, colour: cobalt_blue}
