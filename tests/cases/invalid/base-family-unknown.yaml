base: {colour: titanium_white, family: grey}
layers:
  - {component: stroma, colour: cobalt_blue}
