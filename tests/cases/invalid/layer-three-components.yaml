base: {colour: titanium_white}
layers:
  - {components: [stroma, collarette, sphincter], colour: cobalt_blue}
