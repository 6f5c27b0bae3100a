base: {colour: {mix: titanium_white}}
layers:
  - {component: stroma, colour: cobalt_blue}
