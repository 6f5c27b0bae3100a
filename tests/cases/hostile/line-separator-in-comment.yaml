# A line separator (U+2028) in a comment: YAML 1.1 breaks the line there, editors do not  so every later line number would be off.
base: {colour: titanium_white}
layers: []
bogus: 1
