base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
render: {size: 256}
