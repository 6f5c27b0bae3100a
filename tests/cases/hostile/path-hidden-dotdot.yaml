base: {colour: titanium_white}
layers:
  - {component: {file: sub/../../x.png}, colour: cobalt_blue}
