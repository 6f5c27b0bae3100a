# A texture file: that is a PNG cut before its end: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/truncated.png}, colour: cobalt_blue}
