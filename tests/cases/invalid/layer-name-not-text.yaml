base: {colour: titanium_white}
layers:
  - {name: 7, component: stroma, colour: cobalt_blue}
