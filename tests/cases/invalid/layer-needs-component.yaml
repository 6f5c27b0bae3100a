base: {colour: titanium_white}
layers:
  - {colour: cobalt_blue}
