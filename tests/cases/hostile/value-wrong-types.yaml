name: 12
seed: twelve
style: [dit-dot]
base: {colour: 7, family: true}
layers:
  - {component: 3, colour: [cobalt_blue], opacity: '0.5', enabled: 'yes please'}
render: {cornea: maybe, quality: 1}
