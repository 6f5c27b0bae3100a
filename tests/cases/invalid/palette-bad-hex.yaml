palette: {my_red: '#ff00'}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
