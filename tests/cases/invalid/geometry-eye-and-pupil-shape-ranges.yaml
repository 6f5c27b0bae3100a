base: {colour: titanium_white}
layers:
  - {component: stroma, colour: cobalt_blue}
geometry: {eye: middle, pupil_ellipticity: 0.5, aqueous_ior: 3}
