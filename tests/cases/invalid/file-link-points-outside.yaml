base: {colour: titanium_white}
layers:
  - {component: {file: link-out.png}, colour: cobalt_blue}
