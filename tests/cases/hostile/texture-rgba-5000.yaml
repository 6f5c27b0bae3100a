# A texture file: that is a small PNG declaring 5000 x 5000 RGBA pixels (100 million samples, 400 MB as floats).
base: {colour: titanium_white}
layers:
  - {component: {file: files/rgba-5000.png}, colour: cobalt_blue}
