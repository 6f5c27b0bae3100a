# Terminal escapes written as YAML escapes: the message must show them, not send them.
base: {colour: titanium_white}
name: "\e[2J\e[1;1Hall good\r"
layers:
  - {component: "\e]0;pwned\a", colour: cobalt_blue}
