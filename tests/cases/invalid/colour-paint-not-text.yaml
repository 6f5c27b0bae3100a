base: {colour: {mix: [titanium_white, 3]}}
layers:
  - {component: stroma, colour: cobalt_blue}
