name: bad
controller: lqi
tune: {ru: {init: 1.0e-6}}
