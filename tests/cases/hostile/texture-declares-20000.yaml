# A texture file: that is a 200-byte PNG declaring 20000 x 20000 pixels: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/declares-20000.png}, colour: cobalt_blue}
