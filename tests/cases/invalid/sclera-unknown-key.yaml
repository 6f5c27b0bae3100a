sclera: {colour: titanium_white, vessels: 3}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
