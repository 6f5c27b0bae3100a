base: {colour: {mix: [titanium_white, cobalt_blue, raw_umber]}}
layers:
  - {component: stroma, colour: cobalt_blue}
