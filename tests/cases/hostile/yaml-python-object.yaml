# object construction must never happen
name: !!python/object/apply:os.system ["touch /tmp/iriscompile-pwned"]
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, opacity: 0.5}
