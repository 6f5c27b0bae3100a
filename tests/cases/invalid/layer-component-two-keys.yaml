base: {colour: titanium_white}
layers:
  - {component: {component: stroma, texture: stroma-detail-1}, colour: cobalt_blue}
