base: {colour: titanium_white}
layers:
  - {component: {file: ../../build/textures/base-blue-1.png}, colour: cobalt_blue}
