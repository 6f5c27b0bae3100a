base: {colour: titanium_white}
layers:
  - {component: {file: [a.png]}, colour: cobalt_blue}
