base: {colour: {mix: [titanium_white], amount: 0.5}}
layers:
  - {component: stroma, colour: cobalt_blue}
