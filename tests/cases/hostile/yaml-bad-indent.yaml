base:
  colour: titanium_white
   family: blue
layers: []
