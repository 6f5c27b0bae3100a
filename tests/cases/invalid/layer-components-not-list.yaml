base: {colour: titanium_white}
layers:
  - {components: stroma, colour: cobalt_blue}
