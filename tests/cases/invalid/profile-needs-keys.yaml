base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry:
  profile:
    sclera: [[0, 12], [10, 11]]
