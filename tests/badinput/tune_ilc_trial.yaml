name: bad
controller: afc
mass: ilc-trial
tune: {kp: {init: 0.3}}
