base: {colour: titanium_white}
layers:
  - {component: {file: /etc/passwd}, colour: cobalt_blue}
