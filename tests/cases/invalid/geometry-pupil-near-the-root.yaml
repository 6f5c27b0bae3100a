base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {iris_diameter: 11, pupil_diameter: 7, pupil_offset: [0.9, 0], pupil_ellipticity: 0.2}
