base: {colour: titanium_white}
layers:
  - {component: stroma, components: [stroma], colour: cobalt_blue}
