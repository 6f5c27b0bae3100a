# 70 layers 0.05 mm apart: the top layers would pass through the cornea (check must say so, not compile).
base: {colour: titanium_white}
geometry: {layer_spacing: 0.05}
layers:
  - {component: stroma, colour: cobalt_blue, repeat: 50}
  - {component: stroma, colour: raw_umber, repeat: 20}
