base: {colour: titanium_white}
layers:
  - {component: {file: 'a.png" #include "/etc/passwd'}, colour: cobalt_blue}
