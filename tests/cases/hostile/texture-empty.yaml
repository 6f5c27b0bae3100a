# A texture file: that is an empty file: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/empty.png}, colour: cobalt_blue}
