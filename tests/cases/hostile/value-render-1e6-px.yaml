base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 0.5}
render: {width: 1000000, height: 1000000}
