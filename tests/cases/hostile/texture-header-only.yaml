# A texture file: that is a PNG that ends in its header: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/header-only.png}, colour: cobalt_blue}
