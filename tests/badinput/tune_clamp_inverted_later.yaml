name: bad
controller: afc
base: {afc: {mass_min: 300}}
tune: {kp: {init: 0.3}}
batch: {axes: {afc.mass_max: [900, 200]}}
