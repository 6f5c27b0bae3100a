# NEL (U+0085), a YAML 1.1 line break, in a note.
base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue, note: "xy"}
