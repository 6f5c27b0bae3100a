base: {colour: titanium_white}
layers:
  - {component: {file: 'irisé.png'}, colour: cobalt_blue}
