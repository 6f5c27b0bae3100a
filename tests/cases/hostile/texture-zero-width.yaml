# A texture file: that is a PNG declaring 0 x 64 pixels: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/zero-width.png}, colour: cobalt_blue}
