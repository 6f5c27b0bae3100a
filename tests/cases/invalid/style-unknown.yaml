style: dit-dots
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
