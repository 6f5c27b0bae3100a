# A texture file: that is a PNG holding 10 of its 64 rows: check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/short-data.png}, colour: cobalt_blue}
