description: !!python/name:os.system
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 0.5}
