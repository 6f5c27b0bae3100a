base: {colour: titanium_white}
layers:
  - {component: {file: no-such-texture.png}, colour: cobalt_blue}
