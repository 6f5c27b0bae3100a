# A texture file: that is a GIF header under a .png name: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/not-a-png.png}, colour: cobalt_blue}
