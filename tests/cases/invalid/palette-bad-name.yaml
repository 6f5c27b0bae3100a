palette: {My-Red: '#ff0000'}
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
