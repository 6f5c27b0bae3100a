# A texture file: that is a PNG whose compressed data is noise (chunks and CRCs intact): check refuses it, naming the file, before compile or povray.
base: {colour: titanium_white}
layers:
  - {component: {file: files/corrupt-data.png}, colour: cobalt_blue}
