base: {colour: titanium_white, under: ivory_blak}
layers:
  - {component: stroma, colour: cobalt_blue}
